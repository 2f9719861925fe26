// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// test_nested_windows_<isa>: nested_windows.cpp compiled for one ISA level,
// run where the CPU has it (this file is compiled for the baseline, so that
// the check below runs anywhere). Exit 77, which ctest counts as skipped,
// where it does not.
#include <cstdio>

#include "nested_windows.h"

int main()
{
    __builtin_cpu_init();
    if (!__builtin_cpu_supports(GK_TEST_ISA)) {
        std::printf("skipped: this CPU does not run %s\n", GK_TEST_ISA);
        return 77;
    }
    const size_t mismatches = gk::test::nested_window_mismatches();
    std::printf("%s: %zu estimate(s) of the nested windows differ from a pass of their "
                "own\n",
                GK_TEST_ISA, mismatches);
    return mismatches == 0 ? 0 : 1;
}
