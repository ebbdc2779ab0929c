#!/usr/bin/env python3
"""Registers a gtest binary's cases with ctest one suite per test, for CMakeLists.txt.

usage: gtest_suites.py BINARY LABEL OUT.cmake [GTEST_FILTER] [NAME_SUFFIX]

Lists the cases that GTEST_FILTER selects (BINARY --gtest_list_tests) and writes OUT.cmake, a
CTest script with one add_test per suite, named SUITE.* (plus NAME_SUFFIX), that runs exactly
that suite's listed cases in one process, labelled LABEL. One process per suite instead of one
per case: a device test's process costs 0.7 s on lavapipe (1.2 s under ASan) before its first
case runs. Writes the file atomically; exits non-zero (failing the build) if the listing fails.
"""
import os
import subprocess
import sys


def cmake_quote(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("$", "\\$").replace(";", "\\;") + '"'


def main():
    binary, label, out = sys.argv[1], sys.argv[2], sys.argv[3]
    gfilter = sys.argv[4] if len(sys.argv) > 4 else ""
    suffix = sys.argv[5] if len(sys.argv) > 5 else ""
    args = [binary, "--gtest_list_tests"]
    if gfilter:
        args.append("--gtest_filter=" + gfilter)
    listing = subprocess.run(args, capture_output=True, text=True, timeout=120)
    if listing.returncode != 0:
        sys.stderr.write(f"gtest_suites.py: {binary} --gtest_list_tests failed:\n{listing.stderr}")
        return 1
    suites = {}
    order = []
    suite = None
    for line in listing.stdout.splitlines():
        if not line.strip() or line.startswith("Running main()"):
            continue
        if not line.startswith(" "):
            suite = line.split("#")[0].strip()
            if suite not in suites:
                suites[suite] = []
                order.append(suite)
        elif suite is not None:
            suites[suite].append(suite + line.split("#")[0].strip())
    lines = []
    for s in order:
        name = s + "*" + suffix
        cases = ":".join(suites[s])
        lines.append(f"add_test({cmake_quote(name)} {cmake_quote(binary)} {cmake_quote('--gtest_filter=' + cases)} --gtest_also_run_disabled_tests)")
        lines.append(f"set_tests_properties({cmake_quote(name)} PROPERTIES LABELS {cmake_quote(label)})")
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
