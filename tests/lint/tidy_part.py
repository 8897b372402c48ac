#!/usr/bin/python3
"""clang-tidy on the project translation units of one part of the tree (the lint.tidy.* tests).

    tidy_part.py SOURCE_DIR BUILD_DIR PART [--exclude PART...] [--cross-compiler CXX]

Why not one clang-tidy per .cpp: each run parses the standard library, Eigen and the
project's headers again and runs every check over all of them (clang-tidy 14 matches system
headers too, then drops what it found there: some 100 000 suppressed warnings a unit), about
20-40 s a unit against a few seconds for the unit's own code. So the units that the build
compiles with the same command line are tidied together, as one unity file that #includes
them, with that command line: the same code under the same flags, parsed once. A unity file
that does not compile where its units do (two units defining the same internal name) falls
back to one run per unit, and says so. Findings are clang-tidy's own lines.

--cross-compiler: BUILD_DIR is a cross build whose compiler (a GCC such as arm-none-eabi-g++)
clang does not stand in for by itself: clang-tidy is given that compiler's target
(-dumpmachine) and its C++ and C library include directories, asked from the compiler with the
units' -m flags (the multilib's headers: -mcpu, -mfloat-abi). GCC's own intrinsic headers
(lib/gcc/TARGET/VERSION/include*) are left to clang's, which it cannot parse otherwise.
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


def cross_arguments(compiler, entry):
    """clang-tidy's --extra-arg list for units that the GCC cross `compiler` builds."""
    machine_flags = [a for a in command_arguments(entry) if a.startswith("-m")]
    try:
        machine = subprocess.run([compiler, "-dumpmachine"], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, check=True).stdout.strip()
        search = subprocess.run([compiler, *machine_flags, "-std=c++20", "-xc++", "-E", "-v",
                                 os.devnull], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, check=True).stderr
    except (OSError, subprocess.CalledProcessError) as error:
        fail(f"cross compiler {compiler}: {error}")
    start = search.find("#include <...> search starts here:")
    end = search.find("End of search list.", start)
    if not machine or start < 0 or end < 0:
        fail(f"cross compiler {compiler}: no target or include directories in its -v output")
    directories = [line.strip() for line in search[start:end].splitlines()[1:] if line.strip()]
    gcc_own = re.compile(r"/lib/gcc/[^/]+/[^/]+/include(-fixed)?$")
    arguments = [f"--target={machine}"]
    arguments += [f"-isystem{os.path.normpath(d)}" for d in directories if not gcc_own.search(d)]
    return arguments


def run_tidy(database_dir, file, extra=()):
    result = subprocess.run(
        ["clang-tidy", "--quiet", "-p", str(database_dir),
         "--extra-arg=-Wno-unknown-warning-option", *[f"--extra-arg={a}" for a in extra],
         str(file)],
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
        fail("usage: tidy_part.py SOURCE_DIR BUILD_DIR PART [--exclude PART...] "
             "[--cross-compiler CXX]")
    source_dir = Path(argv[1]).resolve()
    build_dir = Path(argv[2]).resolve()
    part = argv[3].rstrip("/")
    excluded = []
    cross_compiler = None
    rest = argv[4:]
    while rest:
        option = rest.pop(0)
        if option == "--exclude":
            while rest and not rest[0].startswith("--"):
                excluded.append(rest.pop(0).rstrip("/"))
        elif option == "--cross-compiler":
            if not rest:
                fail("--cross-compiler needs the compiler's path")
            cross_compiler = rest.pop(0)
        else:
            fail(f"unknown argument '{option}' (expected --exclude or --cross-compiler)")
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
    extra = cross_arguments(cross_compiler, entries[units[0]]) if cross_compiler else []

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
        outputs = pool.map(lambda job: run_tidy(job[0], job[1], extra), jobs)
        for (database_dir, file, members), output in zip(jobs, outputs):
            if len(members) > 1 and COMPILE_ERROR.search(output):
                first = COMPILE_ERROR.search(output).group(0)
                notes.append(f"lint: {len(members)} units do not compile as one ({first}); "
                             "tidied one by one")
                for own in pool.map(lambda m: run_tidy(build_dir, m, extra), members):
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
