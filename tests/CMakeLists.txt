# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Catch2 2.13 (Debian's catch2 package ships the single header).
find_package(Catch2 2 REQUIRED)
add_library(gk_catch_main OBJECT catch_main.cpp)
target_link_libraries(gk_catch_main PUBLIC Catch2::Catch2)

# One folder per library under src/, mirroring it.
add_subdirectory(render)
if(GK_BUILD_DENOISER)
    add_subdirectory(denoise)
    add_subdirectory(cli)
    add_subdirectory(paper)
    add_subdirectory(faults)
    add_subdirectory(bad)
    add_subdirectory(fuzz)
    add_subdirectory(farm)
    add_subdirectory(sdk)
endif()

# --- Blender extension (scripts/blender/gkdenoise_blender, docs/blender.md) ---
# Renders two tiny Cycles frames with bpy 4.2 and denoises them through the
# add-on. Skipped (exit 77) when no Python with bpy is found: $GK_BPY_PYTHON,
# else .venv-interop/ at the source root (docs/interop.md).
if(GK_BUILD_DENOISER)
    add_test(NAME blender_addon
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_blender_tests.sh
                     $<TARGET_FILE:gkrender> $<TARGET_FILE:gkdenoise> ${PROJECT_SOURCE_DIR})
    set_tests_properties(blender_addon PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
# --- end of the Blender extension block ---

# Every Catch2 case is reached by some ctest entry (a case with no tag that an
# add_test selects would compile and never run).
set(_catch2_executables $<TARGET_FILE:test_render>)
if(GK_BUILD_DENOISER)
    list(APPEND _catch2_executables $<TARGET_FILE:test_denoise_filters>
                                    $<TARGET_FILE:gk_cli_tests>)
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME every_catch2_case_runs
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/every_catch2_case_runs.py
                 ${CMAKE_CTEST_COMMAND} ${PROJECT_BINARY_DIR} ${_catch2_executables})
