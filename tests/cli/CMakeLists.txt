# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Tests of the gkdenoise program: colour, the --denoise pipeline, the command
# line (run through the real binary) and equivalence with oiiotool.
add_executable(gk_cli_tests
    test_color.cpp
    test_command_line.cpp
    test_denoise_op.cpp
    test_gkdenoise_errors.cpp
    test_gkrender_memory.cpp
    test_oiiotool_equivalence.cpp
    test_production_renders.cpp
    test_support.cpp
    test_temporal.cpp)
target_link_libraries(gk_cli_tests PRIVATE gk_catch_main gk_cli)
# The tests run the real program, with the plugins and the shipped OCIO config
# where an install would have them (build/lib/gkdenoise/plugins, build/share).
add_dependencies(gk_cli_tests gkdenoise gkrender gk_test_plugins)
find_program(OIIOTOOL_EXECUTABLE oiiotool)
target_compile_definitions(gk_cli_tests PRIVATE
    GK_GKDENOISE_BIN="$<TARGET_FILE:gkdenoise>"
    GK_GKRENDER_BIN="$<TARGET_FILE:gkrender>"
    GK_TEST_OUT_OF_TREE_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/denoise/out_of_tree_plugins"
    GK_OIIOTOOL_BIN="${OIIOTOOL_EXECUTABLE}"
    GK_SHIPPED_OCIO="${PROJECT_SOURCE_DIR}/config/ocio/config.ocio")

foreach(tag color command_line pipeline errors binary production temporal)
    add_test(NAME cli.${tag} COMMAND gk_cli_tests "[${tag}]")
endforeach()
if(OIIOTOOL_EXECUTABLE)
    add_test(NAME cli.oiiotool_equivalence COMMAND gk_cli_tests "[oiiotool]")
else()
    message(WARNING "oiiotool not found (Debian: openimageio-tools): the oiiotool "
                    "equivalence test of gkdenoise is not registered")
endif()
