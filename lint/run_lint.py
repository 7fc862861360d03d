#!/usr/bin/env python3
"""make lint: clang-tidy (.clang-tidy) and cppcheck over include/ffplan, through lint/ffplan_lint.cpp.

A finding fails the run unless it is listed, with the reason, in lint/clang-tidy-known.txt (clang-tidy; keyed by
file, check and message (or re:REGEX for the message), not by line, so that edits elsewhere in a header do not invalidate it) or suppressed in
lint/cppcheck-suppressions.txt (cppcheck). Listed findings that no longer occur are reported so that the list can
shrink. Prints the count of findings by check.
"""
import collections
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TU = "lint/ffplan_lint.cpp"
FLAGS = ["-std=c++17", "-Iinclude", "-isystem", "/usr/include/eigen3"]
TIDY = os.environ.get("CLANG_TIDY", "clang-tidy-14")
CPPCHECK = os.environ.get("CPPCHECK", "cppcheck")


def known_list(path):
    keys = {}
    with open(os.path.join(ROOT, path)) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            key, _, why = line.partition("  # ")
            keys[key.strip()] = why.strip()
    return keys


def run_tidy():
    out = subprocess.run([TIDY, "--quiet", TU, "--"] + FLAGS, cwd=ROOT, capture_output=True, text=True)
    found = []
    for line in out.stdout.splitlines():
        m = re.match(r"^(.*?):(\d+):\d+: (warning|error): (.*) \[([\w.,-]+)\]$", line)
        if m:
            path = os.path.relpath(m.group(1), ROOT) if os.path.isabs(m.group(1)) else m.group(1)
            found.append((path, int(m.group(2)), m.group(5), m.group(4)))
    if out.returncode not in (0, 1) and not found:
        sys.exit(f"clang-tidy failed:\n{out.stderr[-2000:]}")
    return found


def run_cppcheck():
    cmd = [CPPCHECK, "--enable=warning,style,performance,portability", "--std=c++17", "--language=c++", "-Iinclude",
           "--suppress=missingIncludeSystem", "--suppressions-list=lint/cppcheck-suppressions.txt", "--inline-suppr",
           "--quiet", "--template={file}:{line}: [{id}] {severity}: {message}", TU]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    found = []
    for line in (out.stdout + out.stderr).splitlines():
        m = re.match(r"^(.*?):(\d+): \[(\w+)\] (\w+): (.*)$", line)
        if m:
            found.append((m.group(1), int(m.group(2)), m.group(3), m.group(5)))
    return sorted(set(found))


def main():
    bad = 0
    tidy = run_tidy()
    known = known_list("lint/clang-tidy-known.txt")
    seen = set()
    print(f"clang-tidy ({TIDY}, .clang-tidy): {len(tidy)} findings")
    for check, n in collections.Counter(f[2] for f in tidy).most_common():
        print(f"  {n:3d} {check}")
    def match(path, check, msg):
        key = f"{path}|{check}|{msg}"
        if key in known:
            return key
        for k in known:  # message given as a regular expression: file|check|re:PATTERN
            kp, kc, km = (k.split("|", 2) + ["", ""])[:3]
            if kp == path and kc == check and km.startswith("re:") and re.fullmatch(km[3:], msg):
                return k
        return None

    for path, line, check, msg in tidy:
        key = match(path, check, msg)
        if key:
            seen.add(key)
            print(f"  known   {path}:{line} [{check}] {msg}  ({known[key]})")
        else:
            bad += 1
            print(f"  NEW     {path}:{line} [{check}] {msg}")
    for key in sorted(set(known) - seen):
        print(f"  gone (remove from lint/clang-tidy-known.txt): {key}")
    cc = run_cppcheck()
    print(f"cppcheck (lint/cppcheck-suppressions.txt applied): {len(cc)} findings")
    for path, line, cid, msg in cc:
        bad += 1
        print(f"  NEW     {path}:{line} [{cid}] {msg}")
        if cid == "syntaxError":
            print("          cppcheck stops at a syntax error and analyses nothing else in the translation unit; "
                  "cppcheck 2.10 misparses `t < Scalar(0) ? ... : (t > T ? T : t)` as a template argument list: "
                  "parenthesising `(t < Scalar(0))` is enough")
    print("lint: clean" if bad == 0 else f"lint: {bad} new finding(s)")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
