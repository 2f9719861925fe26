# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
add_executable(test_render test_phase.cpp test_transport.cpp test_grid_lookups.cpp
                           test_environment.cpp test_guides.cpp test_renderer.cpp test_scene_file.cpp
                           test_transforms.cpp test_animation.cpp test_exr_camera.cpp
                           test_pixel_filter.cpp test_half_render.cpp test_render_cli.cpp)
target_link_libraries(test_render PRIVATE gk_catch_main gk_render_cli)
add_test(NAME render COMMAND test_render WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The command line: errors exit non-zero and leave no file behind.
add_test(NAME gkrender_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/gkrender_cli_test.sh $<TARGET_FILE:gkrender>
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
