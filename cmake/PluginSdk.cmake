# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# The plugin SDK: what a filter plugin built outside this tree needs. Installed
# as the `sdk` component:
#   include/gkdenoise/filter_plugin.h        the versioned C ABI
#   include/gkdenoise/plugin_sdk/*.h         the helpers our plugins use
#                                            (window_filter.h needs OpenImageIO)
#   lib/cmake/gkdenoise/                     find_package(gkdenoise) ->
#                                            gkdenoise::plugin_sdk
#   lib/pkgconfig/gkdenoise-plugin-sdk.pc    pkg-config --cflags
# tests/sdk builds a plugin against an install of it and loads it.
include(CMakePackageConfigHelpers)

add_library(gk_plugin_sdk INTERFACE)
add_library(gkdenoise::plugin_sdk ALIAS gk_plugin_sdk)
set_target_properties(gk_plugin_sdk PROPERTIES EXPORT_NAME plugin_sdk)
target_include_directories(gk_plugin_sdk INTERFACE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

set(GK_SDK_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/gkdenoise)
install(TARGETS gk_plugin_sdk EXPORT gkdenoiseTargets COMPONENT sdk)
install(FILES ${PROJECT_SOURCE_DIR}/include/gkdenoise/filter_plugin.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gkdenoise COMPONENT sdk)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/plugins/common/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gkdenoise/plugin_sdk COMPONENT sdk
        FILES_MATCHING PATTERN "*.h")
install(EXPORT gkdenoiseTargets NAMESPACE gkdenoise:: DESTINATION ${GK_SDK_CMAKE_DIR}
        COMPONENT sdk)

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/gkdenoiseConfig.cmake.in
    ${PROJECT_BINARY_DIR}/sdk/gkdenoiseConfig.cmake INSTALL_DESTINATION ${GK_SDK_CMAKE_DIR}
    PATH_VARS GK_PLUGIN_SUBDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/sdk/gkdenoiseConfigVersion.cmake
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
file(RELATIVE_PATH GK_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" GK_PC_TO_PREFIX "${GK_PC_TO_PREFIX}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/gkdenoise-plugin-sdk.pc.in
               ${PROJECT_BINARY_DIR}/sdk/gkdenoise-plugin-sdk.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/sdk/gkdenoiseConfig.cmake
              ${PROJECT_BINARY_DIR}/sdk/gkdenoiseConfigVersion.cmake
        DESTINATION ${GK_SDK_CMAKE_DIR} COMPONENT sdk)
install(FILES ${PROJECT_BINARY_DIR}/sdk/gkdenoise-plugin-sdk.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT sdk)
