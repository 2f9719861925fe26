# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Small utilities shared by both programs: the AOV layer list, atomic output,
# spelling hints, user strings cut short for messages, frame sequences, the
# progress bar, Ctrl-C as a request, the peak memory and its reuse, loops
# split across the pool.
add_library(gk_common STATIC aov_layers.cpp atomic_output.cpp exr_compression.cpp frames.cpp parallel_chunks.cpp
                              image_check.cpp interrupt.cpp memory_reuse.cpp peak_memory.cpp progress.cpp spelling.cpp crash_report.cpp echo.cpp input_file.cpp
                              user_attribute.cpp)
target_include_directories(gk_common PUBLIC ${PROJECT_SOURCE_DIR}/src
                                            ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(gk_common PUBLIC OpenImageIO::OpenImageIO)
