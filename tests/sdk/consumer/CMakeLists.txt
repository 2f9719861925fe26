# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# A filter plugin built as a third party builds one: against an installed
# gkdenoise SDK found by find_package, from tests/denoise/out_of_tree_plugin.c.
cmake_minimum_required(VERSION 3.20)
project(sdk_consumer LANGUAGES C CXX)
find_package(gkdenoise 0.1 CONFIG REQUIRED)

add_library(sdk_tiny MODULE ${PLUGIN_SOURCE})
set_target_properties(sdk_tiny PROPERTIES PREFIX "" OUTPUT_NAME sdk_tiny
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins
                      C_VISIBILITY_PRESET hidden)
target_compile_definitions(sdk_tiny PRIVATE TEST_PLUGIN_NAME="sdk_tiny"
                           TEST_PLUGIN_API_VERSION=GKD_FILTER_API_VERSION)
target_link_libraries(sdk_tiny PRIVATE gkdenoise::plugin_sdk)

# The helper headers compile from the install, without gkdenoise's tree.
add_library(sdk_helpers OBJECT helpers.cpp)
set_target_properties(sdk_helpers PROPERTIES CXX_STANDARD 17)
target_link_libraries(sdk_helpers PRIVATE gkdenoise::plugin_sdk)
