#!/usr/bin/env python3
"""Runs every command block of the README from a temporary folder and checks its output's shape.

A command block is an indented block whose first line starts with "$ " (the prompt). Each "$ "
line is a command (with the lines that continue it, until bash can parse it), the lines after
it up to the next prompt its expected output. A block is skipped when the README marks it on a
line before it with

    <!-- readme-test: skip (REASON) -->

where REASON says why: hardware, root, or minutes of wall time.

All blocks run in one temporary folder, in README order (later blocks use the files earlier
ones wrote), through bash with `build/release/app/ipamacs` a link to the binary under test and
`ipamacs` on PATH; the folder holds links to the repository's folders except data/ and build/,
so the CLI finds its data through its data root (docs/packaging.md), not the working folder.

Shape: every expected line must match an output line, in order (other output lines may come
between), after numbers are replaced by 0 and runs of blanks by one; "…" in an expected line
matches any text, a line of only "…" any lines. A command shown without output must end with
status 0. Exit status: 0 all good, 1 a block failed (its command, expected and actual output
printed).

    tests/readme/run_readme.py IPAMACS REPO_ROOT WORK_DIR
"""
import os
import re
import shutil
import subprocess
import sys
import time

NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def normalise(line):
    line = line.replace("\u2212", "-")  # U+2212 minus as printed in formulas
    line = NUMBER.sub("0", line)
    return re.sub(r"\s+", " ", line).strip()


def pattern(expected):
    parts = [re.escape(p) for p in normalise(expected).split("…")]
    return re.compile(".*".join(parts))


def complete(command):
    """True when bash can parse `command` (no open quote, loop or continuation)."""
    if command.rstrip().endswith("\\"):
        return False
    r = subprocess.run(["bash", "-n", "-c", command], capture_output=True, text=True)
    return r.returncode == 0


def blocks(readme):
    lines = open(readme, encoding="utf-8").read().split("\n")
    i = 0
    skip = None
    while i < len(lines):
        line = lines[i]
        m = re.match(r"\s*<!-- readme-test: skip \((.+)\) -->", line)
        if m:
            skip = m.group(1)
            i += 1
            continue
        if line.startswith("    ") and (i == 0 or lines[i - 1].strip() == ""):
            j = i
            body = []
            while j < len(lines) and (lines[j].startswith("    ") or (
                    lines[j].strip() == "" and j + 1 < len(lines) and lines[j + 1].startswith("    "))):
                body.append(lines[j][4:])
                j += 1
            if body and body[0].startswith("$ "):
                yield i + 1, body, skip
            skip = None
            i = j
            continue
        if line.strip():
            skip = None if not line.startswith("<!--") else skip
        i += 1


def steps(body):
    """(command, expected lines) of a block."""
    out = []
    k = 0
    while k < len(body):
        if not body[k].startswith("$ "):
            k += 1
            continue
        command = body[k][2:]
        k += 1
        while not complete(command) and k < len(body):
            command += "\n" + body[k]
            k += 1
        expected = []
        while k < len(body) and not body[k].startswith("$ "):
            expected.append(body[k])
            k += 1
        out.append((command, expected))
    return out


def shape_ok(expected, actual):
    actual_n = [normalise(a) for a in actual]
    pos = 0
    for e in expected:
        if not e.strip() or e.strip() == "…":
            continue
        p = pattern(e)
        while pos < len(actual_n) and not p.fullmatch(actual_n[pos]):
            pos += 1
        if pos == len(actual_n):
            return e
        pos += 1
    return None


def main():
    ipamacs, root, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(os.path.join(work, "build", "release", "app"))
    os.makedirs(os.path.join(work, "bin"))
    os.symlink(os.path.abspath(ipamacs), os.path.join(work, "build", "release", "app", "ipamacs"))
    os.symlink(os.path.abspath(ipamacs), os.path.join(work, "bin", "ipamacs"))
    for name in os.listdir(root):
        if name in ("data", "build", ".git") or name.startswith("."):
            continue
        os.symlink(os.path.join(root, name), os.path.join(work, name))
    env = dict(os.environ, PATH=os.path.join(work, "bin") + ":" + os.environ["PATH"])
    failed = 0
    ran = skipped = 0
    start_all = time.time()
    for line_no, body, skip in blocks(os.path.join(root, "README.md")):
        if skip:
            print(f"README.md:{line_no}: skipped ({skip})")
            skipped += 1
            continue
        for command, expected in steps(body):
            t0 = time.time()
            r = subprocess.run(["bash", "-c", command], cwd=work, env=env, capture_output=True,
                               text=True, timeout=600)
            actual = (r.stdout + r.stderr).split("\n")
            wrong = shape_ok(expected, actual)
            # A command shown without output must succeed; one shown with its output (an error
            # message, a refusal) may end with any status, its output is what is checked.
            if wrong is None and r.returncode != 0 and not any(e.strip() for e in expected):
                wrong = f"(no output shown, but the command ended with status {r.returncode})"
            took = time.time() - t0
            ran += 1
            if wrong is not None:
                failed += 1
                print(f"README.md:{line_no}: FAILED ({took:.1f} s, status {r.returncode}): $ {command}")
                print(f"  expected line not found: {wrong}")
                print("  output:\n    " + "\n    ".join(actual[:60]))
            else:
                print(f"README.md:{line_no}: ok ({took:.1f} s): $ {command.splitlines()[0][:90]}")
    print(f"readme: {ran} commands run, {skipped} blocks skipped, {failed} failed, "
          f"{time.time() - start_all:.0f} s")
    if failed == 0:
        print("OK")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
