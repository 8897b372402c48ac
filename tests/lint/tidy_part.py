#!/usr/bin/python3
"""clang-tidy on the project translation units of one part of the tree (the lint.tidy.* tests).

    tidy_part.py SOURCE_DIR BUILD_DIR PART [--exclude PART...]

Why not one clang-tidy per .cpp: each run parses the standard library, Eigen and the
project's headers again and runs every check over all of them (clang-tidy 14 matches system
headers too, then drops what it found there: some 100 000 suppressed warnings a unit), about
20-40 s a unit against a few seconds for the unit's own code. So the units that the build
compiles with the same command line are tidied together, as one unity file that #includes
them, with that command line: the same code under the same flags, parsed once. A unity file
that does not compile where its units do (two units defining the same internal name) falls
back to one run per unit, and says so. Findings are clang-tidy's own lines.
Exit status: 0 clean, 1 findings, 2 usage or set-up error.
"""
import concurrent.futures
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path


def fail(message):
    print(f"lint: {message}", file=sys.stderr)
    sys.exit(2)


def command_arguments(entry):
    if "arguments" in entry:
        return list(entry["arguments"])
    return shlex.split(entry["command"])


def group_key(entry, file):
    """The command line without its output and input: units with equal keys compile alike."""
    arguments = command_arguments(entry)
    kept = []
    skip = False
    for argument in arguments:
        if skip:
            skip = False
            continue
        if argument in ("-o", "-c"):
            skip = argument == "-o"
            continue
        if argument == file or os.path.normpath(os.path.join(entry["directory"], argument)) == file:
            continue
        kept.append(argument)
    return entry["directory"], tuple(kept)


def run_tidy(database_dir, file):
    result = subprocess.run(
        ["clang-tidy", "--quiet", "-p", str(database_dir),
         "--extra-arg=-Wno-unknown-warning-option", str(file)],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, check=False)
    return result.stdout


FINDING = re.compile(r"(warning|error):")
COMPILE_ERROR = re.compile(r"error: .*\[clang-diagnostic-error")


def findings(output):
    """clang-tidy's finding lines, each with the three lines that show where."""
    lines = output.splitlines()
    shown = []
    for index, line in enumerate(lines):
        if FINDING.search(line):
            shown.extend(lines[index:index + 4])
    return shown


def main(argv):
    if len(argv) < 4:
        fail("usage: tidy_part.py SOURCE_DIR BUILD_DIR PART [--exclude PART...]")
    source_dir = Path(argv[1]).resolve()
    build_dir = Path(argv[2]).resolve()
    part = argv[3].rstrip("/")
    excluded = []
    if len(argv) > 4:
        if argv[4] != "--exclude":
            fail(f"unknown argument '{argv[4]}' (expected --exclude)")
        excluded = [p.rstrip("/") for p in argv[5:]]
    database_file = build_dir / "compile_commands.json"
    if not database_file.is_file():
        fail(f"no {database_file}")
    try:
        database = json.loads(database_file.read_text())
    except (OSError, ValueError) as error:
        fail(f"{database_file}: {error}")
    entries = {}
    for entry in database:
        file = os.path.normpath(os.path.join(entry["directory"], entry["file"]))
        entries.setdefault(file, entry)  # the first, as clang-tidy -p takes it

    units = []
    for path in sorted((source_dir / part).rglob("*.cpp")):
        relative = path.relative_to(source_dir).as_posix()
        if "/build/" in f"/{relative}" or any(relative.startswith(p + "/") for p in excluded):
            continue
        if str(path) in entries:
            units.append(str(path))
    if not units:
        print(f"lint: no translation units under {part}")
        return 0

    groups = {}
    for unit in units:
        groups.setdefault(group_key(entries[unit], unit), []).append(unit)

    work_dir = build_dir / "lint" / part.replace("/", ".")
    work_dir.mkdir(parents=True, exist_ok=True)
    jobs = []  # (database dir, file to tidy, the units it stands for)
    for index, ((directory, arguments), members) in enumerate(sorted(groups.items())):
        if len(members) == 1:
            jobs.append((build_dir, members[0], members))
            continue
        group_dir = work_dir / f"unity{index}"
        group_dir.mkdir(exist_ok=True)
        unity = group_dir / "unity.cpp"
        unity.write_text("".join(
            f'#include "{m}"  // NOLINT(bugprone-suspicious-include)\n' for m in members))
        command = list(arguments) + ["-c", str(unity)]
        (group_dir / "compile_commands.json").write_text(json.dumps(
            [{"directory": directory, "file": str(unity), "arguments": command}], indent=1))
        jobs.append((group_dir, str(unity), members))

    shown = []
    notes = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        outputs = pool.map(lambda job: run_tidy(job[0], job[1]), jobs)
        for (database_dir, file, members), output in zip(jobs, outputs):
            if len(members) > 1 and COMPILE_ERROR.search(output):
                first = COMPILE_ERROR.search(output).group(0)
                notes.append(f"lint: {len(members)} units do not compile as one ({first}); "
                             "tidied one by one")
                for own in pool.map(lambda m: run_tidy(build_dir, m), members):
                    shown.extend(findings(own))
                continue
            shown.extend(findings(output))
    for note in notes:
        print(note)
    if shown:
        print("\n".join(shown), file=sys.stderr)
        print("lint: clang-tidy findings above", file=sys.stderr)
        return 1
    print(f"lint: {len(units)} translation units under {part} tidy "
          f"({len(jobs)} clang-tidy runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
