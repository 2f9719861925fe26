# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Thin mains over the libraries in src/.
add_executable(gkrender gkrender.cpp)
target_link_libraries(gkrender PRIVATE gk_render_cli)
install(TARGETS gkrender RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(GK_BUILD_DENOISER)
    add_executable(gkdenoise gkdenoise.cpp)
    target_link_libraries(gkdenoise PRIVATE gk_cli)
    install(TARGETS gkdenoise RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
