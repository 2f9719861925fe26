# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Filter plugin host: discovery, dlopen, descriptor and parameter checks.
add_library(gk_denoise_plugins STATIC plugin_host.cpp pixel_repair.cpp)
target_include_directories(gk_denoise_plugins PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                     ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(gk_denoise_plugins PRIVATE GK_PLUGIN_SUBDIR="${GK_PLUGIN_SUBDIR}")
target_link_libraries(gk_denoise_plugins PUBLIC gk_common ${CMAKE_DL_LIBS}
                                                OpenImageIO::OpenImageIO_Util)

# --- gk_denoise: OCIO colour, CIE Lab, the --denoise operation -------------
# (owned by the gkdenoise program work; the block above is the plugin host's)
add_library(gk_denoise STATIC color.cpp denoise_op.cpp input_checks.cpp layer_lookup.cpp
            renderer_presets.cpp deep_redistribute.cpp half_buffers.cpp remainder.cpp temporal_window.cpp
            lab_error.cpp)
target_include_directories(gk_denoise PUBLIC ${PROJECT_SOURCE_DIR}/src
                                             ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(gk_denoise PUBLIC gk_denoise_plugins gk_common OpenImageIO::OpenImageIO
                                        PkgConfig::OCIO)
