# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
add_subdirectory(common)
add_subdirectory(render)
add_subdirectory(render_cli)
if(GK_BUILD_DENOISER)
    add_subdirectory(denoise)
    add_subdirectory(cli)
endif()
add_subdirectory(tools)
if(GK_BUILD_DENOISER)
    add_subdirectory(farm)
endif()
