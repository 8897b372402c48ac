#!/usr/bin/python3
"""Cross-check `flyshift-dbc decode` against Debian's python3-canmatrix.

For every DBC file given (and every *.dbc under --corpus), canmatrix loads the file, random
payloads are made for every frame (for multiplexed frames also payloads with each
multiplexor value set), canmatrix decodes them, and the same payloads, written as a candump
log, are decoded by `flyshift-dbc decode --csv`. Every decoded signal of every frame is
compared: the set of signals present, the raw value exactly, and the physical value within
a relative tolerance of 1e-9 (absolute 1e-9 near zero): canmatrix computes in Decimal,
flyshift-dbc in double, and the largest relative rounding error of raw * factor + offset in
double is a few 1e-16.

Exclusions (counted and listed in the report, never silently): files canmatrix cannot
load; frames whose canmatrix decode raises; frames canmatrix sizes differently from the
DBC; known canmatrix defects listed in KNOWN_CANMATRIX_DEFECTS with the reason.

Exit status 0 when no unexplained mismatch is found.
"""
import argparse
import contextlib
import io
import json
import math
import os
import random
import subprocess
import sys
import warnings

warnings.filterwarnings("ignore")
import logging  # noqa: E402

logging.disable(logging.CRITICAL)

import canmatrix.formats  # noqa: E402

FRAMES_PER_MESSAGE = 12
FRAMES_PER_MUX_VALUE = 2
MAX_MUX_VALUES = 32
RELATIVE_TOLERANCE = 1e-9
ABSOLUTE_TOLERANCE = 1e-9

VALID_FRAME_LENGTHS = set(range(9)) | {12, 16, 20, 24, 32, 48, 64}

# Known defects of canmatrix (checked by hand against the DBC text and cantools' reading);
# a signal-presence difference is explained only when it fits one of them exactly.
DEFECT_SIMPLE_MUX_DROPPED = (
    "canmatrix drops simple-multiplexed signals (mN without SG_MUL_VAL_) in a message that "
    "uses SG_MUL_VAL_ for others")
DEFECT_TOP_MULTIPLEXOR_DROPPED = (
    "canmatrix's extended-multiplexing decode omits a top-level multiplexor (M) that is not "
    "on the chain it follows")
DEFECT_FAILED_MESSAGE_LINE = (
    "canmatrix could not parse a BO_ line (id above 0x7FF without bit 31) and attached the "
    "following signals to the previous message")
DEFECT_OTHER_CHAIN = (
    "canmatrix follows one multiplexor chain only; signals under another top-level "
    "multiplexor (independent or cascaded from it) are left out")
INPUT_SIGNAL_BEYOND_MESSAGE = (
    "input defect: the signal runs past the end of its message (flyshift-dbc check reports "
    "signal-beyond-length and decode leaves it out; canmatrix decodes a truncated bit string)")
DEFECT_LOWERCASE_MULTIPLEXOR = (
    "canmatrix does not treat a lone 'm' indicator as a multiplexor, so it drops the "
    "multiplexor and the signals that SG_MUL_VAL_ hangs off it")


def set_bits(payload, start_bit, length, is_little_endian, value):
    """Writes `value` into the DBC-numbered bits of the signal (our own helper, only to
    steer the multiplexor of random test frames)."""
    if is_little_endian:
        for k in range(length):
            n = start_bit + k
            bit = (value >> k) & 1
            payload[n // 8] = (payload[n // 8] & ~(1 << (n % 8))) | (bit << (n % 8))
        return
    first = 8 * (start_bit // 8) + 7 - start_bit % 8
    for k in range(length):
        n = first + k
        bit = (value >> (length - 1 - k)) & 1
        byte, pos = n // 8, 7 - n % 8
        payload[byte] = (payload[byte] & ~(1 << pos)) | (bit << pos)


def dbc_start_bit(signal):
    return signal.get_startbit(bit_numbering=1, start_little=True)


def payloads_for(frame, rng):
    size = frame.size
    out = [bytearray(rng.getrandbits(8) for _ in range(size)) for _ in range(FRAMES_PER_MESSAGE)]
    if size == 0:
        return [bytearray()]
    muxers = [s for s in frame.signals if s.is_multiplexer]
    for muxer in muxers:
        values = set()
        for s in frame.signals:
            if s.mux_val is not None and (not frame.is_complex_multiplexed or
                                          s.muxer_for_signal in (None, muxer.name)):
                values.add(int(s.mux_val))
            for rng_pair in getattr(s, "mux_val_grp", None) or []:
                if s.muxer_for_signal == muxer.name:
                    values.add(int(rng_pair[0]))
                    values.add(int(rng_pair[1]))
        for value in sorted(values)[:MAX_MUX_VALUES]:
            for _ in range(FRAMES_PER_MUX_VALUE):
                payload = bytearray(rng.getrandbits(8) for _ in range(size))
                try:
                    set_bits(payload, dbc_start_bit(muxer), muxer.size, muxer.is_little_endian,
                             value)
                except IndexError:
                    continue
                out.append(payload)
    return out


def canmatrix_expectation(frame, payload):
    decoded = frame.decode(bytes(payload))
    result = {}
    for name, value in decoded.items():
        if not hasattr(value, "raw_value"):
            continue
        raw = value.raw_value
        phys = value.phys_value
        result[name] = (raw, float(phys))
    return result


def candump_line(index, frame, payload, identifier):
    ident_value, extended = identifier
    ident = ("%08X" % ident_value) if extended else ("%03X" % ident_value)
    data = payload.hex().upper()
    separator = "##0" if (frame.is_fd or len(payload) > 8) else "#"
    return "(%d.000000) can0 %s%s%s\n" % (index, ident, separator, data)


def same_number(ours, theirs):
    if math.isnan(theirs) and math.isnan(ours):
        return True
    if math.isinf(theirs) or math.isinf(ours):
        return ours == theirs
    return math.isclose(ours, theirs, rel_tol=RELATIVE_TOLERANCE, abs_tol=ABSOLUTE_TOLERANCE)


def compare_file(path, tool, work_dir, rng, report):
    name = os.path.basename(path)
    entry = {"file": name, "messages": 0, "signals": 0, "frames": 0, "values": 0, "mismatches": [],
             "excluded_frames": 0, "notes": []}
    captured = io.StringIO()
    try:
        with contextlib.redirect_stdout(captured), contextlib.redirect_stderr(captured):
            loaded = canmatrix.formats.loadp(path)
        database = next(iter(loaded.values()))
    except Exception as error:  # canmatrix's failure to load is an exclusion, reported
        entry["excluded"] = "canmatrix cannot load: %s" % (str(error).splitlines() or ["?"])[0]
        report["files"].append(entry)
        return
    # The messages whose BO_ line canmatrix failed on, with the signals written under them
    # in the file (which canmatrix then attaches to the message before).
    failed_message_lines = set()
    if "b'BO_ " in captured.getvalue():
        failed_message_lines = signals_under_unparsed_messages(path, database)
    lowercase_multiplexor = messages_with_lowercase_multiplexor(path)
    file_ids = message_file_ids(path)
    entry["explained"] = {}
    entry["id_disagreements"] = 0
    log_path = os.path.join(work_dir, name + ".log")
    expectations = []
    signal_names = set()
    with open(log_path, "w") as log:
        for frame in database.frames:
            if frame.size not in VALID_FRAME_LENGTHS:
                entry["excluded_frames"] += 1
                entry["notes"].append("%s: length %d is no CAN (FD) frame length; no log line "
                                      "can carry it" % (frame.name, frame.size))
                continue
            # The frame goes into the log under the id flyshift-dbc reads from the BO_ line,
            # so that an id the two read differently still has its signals compared.
            theirs = (frame.arbitration_id.id, bool(frame.arbitration_id.extended))
            identifier = flyshift_identifier(file_ids.get(frame.name), theirs)
            if identifier != theirs:
                entry["id_disagreements"] += 1
                entry["notes"].append(
                    "%s: BO_ id %d read by canmatrix as %s 0x%X, by flyshift-dbc as %s 0x%X "
                    "(warning message-id); compared under flyshift-dbc's id" % (
                        frame.name, file_ids[frame.name],
                        "extended" if theirs[1] else "standard", theirs[0],
                        "extended" if identifier[1] else "standard", identifier[0]))
            compared_any = False
            for payload in payloads_for(frame, rng):
                try:
                    expected = canmatrix_expectation(frame, payload)
                except Exception as error:
                    entry["excluded_frames"] += 1
                    note = "%s: canmatrix decode raised %s" % (frame.name, type(error).__name__)
                    if note not in entry["notes"]:
                        entry["notes"].append(note)
                    continue
                index = len(expectations) + 1
                log.write(candump_line(index, frame, payload, identifier))
                expectations.append((frame, payload, expected))
                compared_any = True
                for signal_name in expected:
                    signal_names.add((frame.name, signal_name))
            if compared_any:
                entry["messages"] += 1
    entry["signals"] = len(signal_names)
    entry["frames"] = len(expectations)
    completed = subprocess.run([tool, "decode", path, log_path, "--csv"], capture_output=True,
                               text=True, encoding="utf-8", errors="replace")
    if completed.returncode != 0:
        entry["mismatches"].append("flyshift-dbc decode failed: %s" % completed.stderr[-500:])
        report["files"].append(entry)
        return
    ours = {}
    lines = completed.stdout.splitlines()
    for line in lines[1:]:
        fields = split_csv(line)
        index = int(fields[0].split(".")[0])
        ours.setdefault(index, {})[fields[5]] = (int(fields[6]), float(fields[7]))
    for index, (frame, payload, expected) in enumerate(expectations, start=1):
        got = ours.get(index, {})
        where = "%s frame %d (%s)" % (frame.name, index, payload.hex())
        if set(got) != set(expected):
            unexplained = []
            for signal_name in sorted(set(got) ^ set(expected)):
                reason = explain(frame, signal_name, signal_name in got, failed_message_lines,
                                 lowercase_multiplexor, set(expected))
                if reason is None:
                    unexplained.append(signal_name)
                else:
                    entry["explained"][reason] = entry["explained"].get(reason, 0) + 1
            if unexplained:
                entry["mismatches"].append("%s: signals differ: only canmatrix %s, only ours %s"
                                           % (where, sorted(set(expected) - set(got)),
                                              sorted(set(got) - set(expected))))
        for signal_name, (raw, phys) in expected.items():
            if signal_name not in got:
                continue
            signal = frame.signal_by_name(signal_name)
            our_bits, our_phys = got[signal_name]
            entry["values"] += 1
            if not signal.is_float:
                our_raw = our_bits
                if signal.is_signed and our_bits >> (signal.size - 1) & 1:
                    our_raw = our_bits - (1 << signal.size)
                if our_raw != int(raw):
                    entry["mismatches"].append("%s %s: raw %d vs canmatrix %d" % (
                        where, signal_name, our_raw, int(raw)))
                    continue
            if not same_number(our_phys, phys):
                entry["mismatches"].append("%s %s: physical %r vs canmatrix %r" % (
                    where, signal_name, our_phys, phys))
    report["files"].append(entry)


def message_file_ids(path):
    """The id each BO_ line writes, by message name."""
    ids = {}
    with open(path, "rb") as raw_file:
        for line in raw_file.read().decode("utf-8", "replace").splitlines():
            words = line.split()
            if len(words) >= 3 and words[0] == "BO_" and words[1].isdigit():
                ids[words[2].rstrip(":")] = int(words[1])
    return ids


def flyshift_identifier(file_id, fallback):
    """(id, extended) as flyshift-dbc's parser reads a BO_ id: bit 31 marks an extended id,
    and an id above 0x7FF without it is read as extended too (29 bits)."""
    if file_id is None:
        return fallback
    if file_id & 0x80000000 or file_id > 0x7FF:
        return (file_id & 0x1FFFFFFF, True)
    return (file_id, False)


def signals_under_unparsed_messages(path, database):
    """Names of the signals the file lists under a BO_ line that canmatrix has no frame for."""
    loaded = {frame.name for frame in database.frames}
    names, current = set(), None
    with open(path, "rb") as raw_file:
        for line in raw_file.read().decode("utf-8", "replace").splitlines():
            words = line.split()
            if len(words) >= 3 and words[0] == "BO_":
                current = words[2].rstrip(":")
            elif len(words) >= 2 and words[0] == "SG_" and current and current not in loaded:
                names.add(words[1])
    return names


def messages_with_lowercase_multiplexor(path):
    """Names of the messages whose SG_ lines use a lone 'm' indicator."""
    names, current = set(), None
    with open(path, "rb") as raw_file:
        for line in raw_file.read().decode("utf-8", "replace").splitlines():
            words = line.split()
            if len(words) >= 3 and words[0] == "BO_":
                current = words[2].rstrip(":")
            elif len(words) >= 3 and words[0] == "SG_" and words[2] == "m" and current:
                names.add(current)
    return names


def fits(signal, size):
    start = dbc_start_bit(signal)
    if signal.is_little_endian:
        return start + signal.size <= size * 8
    return 8 * (start // 8) + 7 - start % 8 + signal.size <= size * 8


def top_multiplexor(frame, signal):
    seen = set()
    while signal is not None and signal.muxer_for_signal is not None and signal.name not in seen:
        seen.add(signal.name)
        signal = frame.signal_by_name(signal.muxer_for_signal)
    return signal


def explain(frame, signal_name, only_ours, failed_message_lines, lowercase_multiplexor,
            canmatrix_names):
    """The known canmatrix defect behind a signal-presence difference, or None."""
    signal = frame.signal_by_name(signal_name)
    if not only_ours:
        if signal is not None and not fits(signal, frame.size):
            return INPUT_SIGNAL_BEYOND_MESSAGE
        # Only a signal that the file writes under a message canmatrix failed to read.
        return DEFECT_FAILED_MESSAGE_LINE if signal_name in failed_message_lines else None
    if frame.name in lowercase_multiplexor:
        return DEFECT_LOWERCASE_MULTIPLEXOR
    if signal is None:
        return None
    if not frame.is_complex_multiplexed:
        return None
    if signal.is_multiplexer and signal.muxer_for_signal is None:
        return DEFECT_TOP_MULTIPLEXOR_DROPPED
    if signal.mux_val is not None and signal.muxer_for_signal is None:
        return DEFECT_SIMPLE_MUX_DROPPED
    top = top_multiplexor(frame, signal)
    if top is not None and top.is_multiplexer and top.name not in canmatrix_names:
        return DEFECT_OTHER_CHAIN
    return None


def split_csv(line):
    fields, current, quoted = [], [], False
    i = 0
    while i < len(line):
        c = line[i]
        if quoted:
            if c == '"' and i + 1 < len(line) and line[i + 1] == '"':
                current.append('"')
                i += 1
            elif c == '"':
                quoted = False
            else:
                current.append(c)
        elif c == '"':
            quoted = True
        elif c == ",":
            fields.append("".join(current))
            current = []
        else:
            current.append(c)
        i += 1
    fields.append("".join(current))
    return fields


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", help="DBC files")
    parser.add_argument("--corpus", help="directory searched for *.dbc")
    parser.add_argument("--tool", required=True, help="flyshift-dbc executable")
    parser.add_argument("--work", required=True, help="directory for the generated logs")
    parser.add_argument("--report", help="write the JSON report here")
    parser.add_argument("--seed", type=int, default=20261212)
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    files = list(args.files)
    if args.corpus and os.path.isdir(args.corpus):
        for root, _, names in sorted(os.walk(args.corpus)):
            files += [os.path.join(root, n) for n in sorted(names) if n.endswith(".dbc")]
    elif args.corpus:
        print("note: no corpus at %s; comparing the given files only" % args.corpus)
    rng = random.Random(args.seed)
    report = {"files": [], "tolerance": {"relative": RELATIVE_TOLERANCE,
                                         "absolute": ABSOLUTE_TOLERANCE}}
    for path in files:
        compare_file(path, args.tool, args.work, rng, report)
    compared = [f for f in report["files"] if "excluded" not in f]
    excluded = [f for f in report["files"] if "excluded" in f]
    totals = {key: sum(f[key] for f in compared) for key in
              ("messages", "signals", "frames", "values", "excluded_frames", "id_disagreements")}
    mismatches = sum(len(f["mismatches"]) for f in compared)
    report["summary"] = dict(totals, files_compared=len(compared), files_excluded=len(excluded),
                             mismatches=mismatches)
    for f in excluded:
        print("excluded %s: %s" % (f["file"], f["excluded"]))
    explained = {}
    for f in compared:
        for reason, count in f.get("explained", {}).items():
            explained[reason] = explained.get(reason, 0) + count
            print("explained %s: %d signal-presence differences: %s" % (f["file"], count, reason))
    report["summary_explained"] = explained
    for f in compared:
        for note in f["notes"]:
            print("note %s: %s" % (f["file"], note))
        for mismatch in f["mismatches"][:5]:
            print("MISMATCH %s: %s" % (f["file"], mismatch))
        if len(f["mismatches"]) > 5:
            print("MISMATCH %s: ... %d more" % (f["file"], len(f["mismatches"]) - 5))
    print("canmatrix agreement: %(files_compared)d files, %(messages)d messages, %(signals)d "
          "signals, %(frames)d frames, %(values)d values compared; %(mismatches)d mismatches; "
          "%(files_excluded)d files and %(excluded_frames)d frames excluded; %(id_disagreements)d "
          "messages whose BO_ id the two read differently (see the notes)" % report["summary"])
    for reason, count in sorted(explained.items()):
        print("  explained (%d signal-presence differences): %s" % (count, reason))
    if args.report:
        with open(args.report, "w") as out:
            json.dump(report, out, indent=1)
    return 0 if mismatches == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
