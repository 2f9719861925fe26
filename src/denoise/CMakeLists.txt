# Filter plugin host: discovery, dlopen, descriptor and parameter checks.
add_library(gk_denoise_plugins STATIC plugin_host.cpp)
target_include_directories(gk_denoise_plugins PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                     ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(gk_denoise_plugins PRIVATE GK_PLUGIN_SUBDIR="${GK_PLUGIN_SUBDIR}")
target_link_libraries(gk_denoise_plugins PUBLIC gk_common ${CMAKE_DL_LIBS}
                                                OpenImageIO::OpenImageIO_Util)
