# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Faults through the real programs: a full disk for every output format,
# SIGINT and SIGTERM during a write, outputs all or none.
add_test(NAME faults
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/faults_test.sh $<TARGET_FILE:gkrender>
                 $<TARGET_FILE:gkdenoise>)
