# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# The bad-input corpus of testdata/bad/: every case a clear error, a
# non-zero exit, no crash and no file left behind.
add_test(NAME bad_inputs
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:gkrender>
                 $<TARGET_FILE:gkdenoise> ${PROJECT_SOURCE_DIR}/testdata/bad)
