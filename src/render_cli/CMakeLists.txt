# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# gk_render_cli: gkrender's logic below its main (the command line, the frame
# plan and its checks, the run), unit-tested in tests/render.
add_library(gk_render_cli STATIC command_line.cpp frame_plan.cpp render_job.cpp)
target_include_directories(gk_render_cli PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gk_render_cli PUBLIC gk_render)
