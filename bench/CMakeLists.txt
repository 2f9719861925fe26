# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Benchmarks are programs, not tests: run them by hand and record the medians
# in docs/benchmarks.md together with the command line.
add_subdirectory(render)
if(GK_BUILD_DENOISER)
    add_subdirectory(denoise)
endif()
