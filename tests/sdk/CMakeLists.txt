# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# The installed plugin SDK (cmake/PluginSdk.cmake): a plugin built against it
# in a temporary prefix, by CMake and by pkg-config, loads in gkdenoise.
add_test(NAME sdk COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_sdk_test.sh ${PROJECT_BINARY_DIR}
                          $<TARGET_FILE:gkdenoise>)
