#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Fails if a Catch2 test case is reached by no ctest entry: a case whose
tags no `add_test` selects compiles, but neither ctest nor CI runs it.

Usage: every_catch2_case_runs.py CTEST BUILD_DIR CATCH2_EXECUTABLE...
Each ctest entry that runs one of the executables is listed again with
--list-test-names-only and its own arguments; their union must be every case
the executable has, hidden ones included."""

import json
import subprocess
import sys


def names(argv: list[str]) -> set[str]:
    out = subprocess.run(argv + ["--list-test-names-only"], capture_output=True,
                         text=True, check=False).stdout
    return {line.strip() for line in out.splitlines() if line.strip()}


def main() -> int:
    ctest, build, executables = sys.argv[1], sys.argv[2], sys.argv[3:]
    listing = subprocess.run([ctest, "--show-only=json-v1", "--test-dir", build],
                             capture_output=True, text=True, check=True).stdout
    tests = json.loads(listing)["tests"]
    unreached = 0
    for exe in executables:
        every = names([exe, "*,[.]"])
        if not every:
            print(f"FAIL: {exe} lists no test cases (does it start?)")
            unreached += 1
        reached: set[str] = set()
        entries = [t for t in tests if t.get("command", [""])[0] == exe]
        for test in entries:
            reached |= names(test["command"])
        missing = sorted(every - reached)
        for name in missing:
            print(f"FAIL: {exe}: '{name}' runs in no ctest entry: give it a tag that "
                  "an add_test selects")
        unreached += len(missing)
        print(f"{exe}: {len(every)} cases, {len(entries)} ctest entries, "
              f"{len(missing)} unreached")
    return 1 if unreached or not executables else 0


if __name__ == "__main__":
    sys.exit(main())
