# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Tests of the filter plugin host and of the filters, run through the
# built plugins exactly as gkdenoise loads them.

# Out-of-tree plugins, built from one source into their own folder (never the
# plugin folder) and loaded through $GKDENOISE_PLUGIN_PATH.
set(GK_TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/out_of_tree_plugins)
add_custom_target(gk_test_plugins)
function(gk_add_test_plugin name api_version source)
    add_library(gk_test_plugin_${name} MODULE ${source})
    set_target_properties(gk_test_plugin_${name} PROPERTIES
        PREFIX ""
        OUTPUT_NAME ${name}
        LIBRARY_OUTPUT_DIRECTORY ${GK_TEST_PLUGIN_DIR}
        C_VISIBILITY_PRESET hidden)
    target_include_directories(gk_test_plugin_${name} PRIVATE ${PROJECT_SOURCE_DIR}/include)
    target_compile_definitions(gk_test_plugin_${name} PRIVATE
        TEST_PLUGIN_NAME="${name}" TEST_PLUGIN_API_VERSION=${api_version} ${ARGN})
    add_dependencies(gk_test_plugins gk_test_plugin_${name})
endfunction()
gk_add_test_plugin(tiny GKD_FILTER_API_VERSION out_of_tree_plugin.c)
gk_add_test_plugin(from_the_future "GKD_FILTER_API_VERSION+1" out_of_tree_plugin.c)
gk_add_test_plugin(version_one 1 v1_plugin.c)
gk_add_test_plugin(poison GKD_FILTER_API_VERSION out_of_tree_plugin.c TEST_PLUGIN_POISON)
gk_add_test_plugin(huge_lab GKD_FILTER_API_VERSION out_of_tree_plugin.c TEST_PLUGIN_HUGE_LAB)
gk_add_test_plugin(scribble GKD_FILTER_API_VERSION out_of_tree_plugin.c TEST_PLUGIN_SCRIBBLE)
gk_add_test_plugin(crash GKD_FILTER_API_VERSION out_of_tree_plugin.c TEST_PLUGIN_CRASH)
gk_add_test_plugin(exits GKD_FILTER_API_VERSION out_of_tree_plugin.c TEST_PLUGIN_EXIT)
gk_add_test_plugin(size_two GKD_FILTER_API_VERSION out_of_tree_plugin.c
                   TEST_PLUGIN_STRUCT_SIZE_TWO)
gk_add_test_plugin(old_layout_claims_two 1 v1_plugin.c V1_CLAIMED_VERSION=2)
gk_add_test_plugin(throws GKD_FILTER_API_VERSION throwing_plugin.cpp)
gk_add_test_plugin(huge_radius GKD_FILTER_API_VERSION out_of_tree_plugin.c
                   TEST_PLUGIN_HUGE_RADIUS)
gk_add_test_plugin(overcounted GKD_FILTER_API_VERSION out_of_tree_plugin.c
                   TEST_PLUGIN_OVERCOUNTED)

add_executable(test_denoise_filters test_plugin_host.cpp test_filters.cpp
                                    test_volume_filter.cpp nested_windows.cpp
                                    test_parallel_chunks.cpp
                                    $<TARGET_OBJECTS:gk_catch_main>)
target_link_libraries(test_denoise_filters PRIVATE gk_denoise_plugins Catch2::Catch2)
# plugins/common: how a plugin reads a job's region and splits its loops.
target_include_directories(test_denoise_filters PRIVATE ${PROJECT_SOURCE_DIR}/plugins)
target_compile_definitions(test_denoise_filters PRIVATE
    GK_TEST_BUILT_PLUGIN_DIR="${PROJECT_BINARY_DIR}/${GK_PLUGIN_SUBDIR}"
    GK_TEST_OUT_OF_TREE_PLUGIN_DIR="${GK_TEST_PLUGIN_DIR}")
add_dependencies(test_denoise_filters gk_filter_plugins gk_test_plugins)
add_test(NAME denoise_filters COMMAND test_denoise_filters)

# The volume filter's nested windows (nested_windows.h) at each ISA the
# plugins are built for, where the vector and scalar updates are fused
# multiply-adds: an executable per level, so that its vector code stays out
# of the baseline tests (plugins/CMakeLists.txt says why), skipped on a CPU
# without the level.
foreach(isa ${GK_PLUGIN_VARIANTS})
    string(REPLACE "x86-64-" "" level ${isa})
    add_library(gk_nested_windows_${level} OBJECT nested_windows.cpp)
    target_compile_options(gk_nested_windows_${level} PRIVATE -march=${isa})
    if(isa STREQUAL "x86-64-v4") # as for the plugins (GCC bug 105593)
        target_compile_options(gk_nested_windows_${level} PRIVATE
                               -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
    target_include_directories(gk_nested_windows_${level} PRIVATE
                               ${PROJECT_SOURCE_DIR}/plugins ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(gk_nested_windows_${level} PRIVATE
                          OpenImageIO::OpenImageIO_Util)
    add_executable(test_nested_windows_${level} nested_windows_main.cpp
                                                $<TARGET_OBJECTS:gk_nested_windows_${level}>)
    target_compile_definitions(test_nested_windows_${level} PRIVATE GK_TEST_ISA="${isa}")
    target_link_libraries(test_nested_windows_${level} PRIVATE
                          OpenImageIO::OpenImageIO_Util)
    add_test(NAME nested_windows_${level} COMMAND test_nested_windows_${level})
    set_tests_properties(nested_windows_${level} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
