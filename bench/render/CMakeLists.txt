# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# renderer bench
# Preprocessing of a large VDB (density grid, majorants, surface mask).
add_executable(bench_preprocess bench_preprocess.cpp)
target_link_libraries(bench_preprocess PRIVATE gk_render)
