#!/usr/bin/python3
"""flyshift-dbc on bad input: every case exits non-zero with a clear message on stderr,
and `generate` leaves no partial output file behind."""
import argparse
import os
import subprocess
import sys


def run(tool, *args):
    return subprocess.run([tool, *args], capture_output=True, text=True, errors="replace")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--tool", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--dbc", required=True, help="a valid DBC file")
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    garbage = os.path.join(args.work, "garbage.dbc")
    with open(garbage, "wb") as out:
        out.write(b"BO_ 12 Broken 8 X\n SG_ : |@@@ \x00\xff\n")
    bad_log = os.path.join(args.work, "bad.log")
    with open(bad_log, "w") as out:
        out.write("(1.000000) can0 0A0#0102030405060708\nthis is not a candump line\n"
                  "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)\n")
    header = os.path.join(args.work, "out", "never.hpp")
    failures = []

    def expect(name, result, code, *fragments):
        if result.returncode != code:
            failures.append("%s: exit %d, expected %d\n%s" % (name, result.returncode, code,
                                                              result.stderr))
        for fragment in fragments:
            if fragment not in result.stderr:
                failures.append("%s: stderr lacks %r:\n%s" % (name, fragment, result.stderr))

    missing = os.path.join(args.work, "missing.dbc")
    expect("missing file", run(args.tool, "check", missing), 2, "missing.dbc: error: no such file")
    expect("garbage strict", run(args.tool, "check", garbage, "--strict"), 1,
           "garbage.dbc:1:15: error: expected ':', found '8'")
    expect("garbage tolerant", run(args.tool, "check", garbage), 1, "garbage.dbc:2:6: warning: expected a signal name")
    expect("unknown option", run(args.tool, "check", args.dbc, "--frobnicate"), 2,
           "--frobnicate")
    expect("unknown subcommand", run(args.tool, "explode", args.dbc), 2, "unknown command 'explode'")
    expect("no subcommand", run(args.tool), 2, "subcommand")
    expect("bad bitrate", run(args.tool, "busload", args.dbc, "--bitrate", "-5"), 2, "bitrate")
    expect("missing log", run(args.tool, "decode", args.dbc, missing + ".log"), 2,
           "cannot open log file")
    result = run(args.tool, "decode", args.dbc, bad_log)
    expect("malformed log line", result, 0, "bad.log:2:", "1 malformed lines",
           "3 frames lost by the recorder (DROPCOUNT)")
    if "ECU_EngineData" not in result.stdout:
        failures.append("malformed log line: the good frame was not decoded")
    result = run(args.tool, "generate", garbage, "--out", header, "--strict")
    expect("generate from garbage", result, 1, "no header written")
    if os.path.exists(header) or os.path.exists(header + ".tmp"):
        failures.append("generate from garbage left %s behind" % header)
    # The catalogue: (name, file contents, arguments after the file, exit, stderr fragments).
    truncated = open(args.dbc, "rb").read()[:2000]
    catalogue = [
        ("empty file", b"", ["--strict"], 1, ["empty_file.dbc: error: the file is empty"]),
        ("blank file", b"\n  \r\n\t\n", ["--strict"], 1, ["the file is empty"]),
        ("binary garbage", bytes(range(256)), ["--strict"], 1,
         ["binary_garbage.dbc:1:1: error: NUL byte: a binary or UTF-16 file"]),
        ("UTF-16", "BU_: A\n".encode("utf-16-le"), ["--strict"], 1,
         ["utf16.dbc:1:2: error: NUL byte"]),
        ("truncated", truncated, ["--strict"], 1, ["truncated.dbc:", "found end of file"]),
        ("absurd id", b"BU_: A\nBO_ 99999999999 M: 8 A\n", ["--strict"], 1,
         ["absurd_id.dbc:2:5: error: a message id out of range: 99999999999"]),
        ("absurd length", b"BU_: A\nBO_ 1 M: 4096 A\n", ["--strict"], 1, ["absurd_length.dbc:2:"]),
    ]
    for name, contents, extra, code, fragments in catalogue:
        path = os.path.join(args.work, name.replace(" ", "_").replace("-", "") .lower() + ".dbc")
        with open(path, "wb") as out:
            out.write(contents)
        expect(name, run(args.tool, "check", path, *extra), code, *fragments)
        # generate from it must not touch an earlier header of the same name
        earlier = path + ".hpp"
        with open(earlier, "w") as out:
            out.write("// earlier header\n")
        expect(name + " (generate)", run(args.tool, "generate", path, "--out", earlier, "--strict"),
               1, "no header written")
        with open(earlier) as kept:
            if kept.read() != "// earlier header\n":
                failures.append("%s: generate changed the earlier %s" % (name, earlier))
        if os.path.exists(earlier + ".tmp"):
            failures.append("%s: generate left %s.tmp behind" % (name, earlier))
    for bitrate in ["abc", "1e400", "0", "nan"]:
        expect("bitrate " + bitrate, run(args.tool, "busload", args.dbc, "--bitrate", bitrate), 2,
               "--bitrate: '%s' is not a positive, finite number of bit/s" % bitrate)
    for failure in failures:
        print("FAIL", failure)
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
