# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Fuzz targets (docs/robustness.md). With GK_FUZZ=ON and clang, each builds as
# a libFuzzer binary, fuzz_<name>; in every build, replay_<name> runs the
# target on tests/fuzz/corpus/<name>/ (seeds and minimised crashers) in ctest.
set(GK_FUZZ_TARGETS command_line scene vdb denoise)
set(GK_FUZZ_LIBS_command_line gk_cli)
set(GK_FUZZ_LIBS_denoise gk_cli)
set(GK_FUZZ_LIBS_scene gk_render)
set(GK_FUZZ_LIBS_vdb gk_render)
foreach(name ${GK_FUZZ_TARGETS})
    add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(replay_${name} PRIVATE ${GK_FUZZ_LIBS_${name}})
    file(GLOB corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*)
    add_test(NAME fuzz_replay.${name} COMMAND replay_${name} ${corpus})
    if(GK_FUZZ)
        add_executable(fuzz_${name} fuzz_${name}.cpp)
        target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
        target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
        target_link_libraries(fuzz_${name} PRIVATE ${GK_FUZZ_LIBS_${name}})
    endif()
endforeach()
# The --denoise chain loads the built filter plugins.
add_dependencies(replay_denoise gk_filter_plugins)
if(GK_FUZZ)
    add_dependencies(fuzz_denoise gk_filter_plugins)
endif()
