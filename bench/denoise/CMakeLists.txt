# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Filter benchmark: the four plugins, loaded as gkdenoise loads them, against
# OpenCV's bilateral filter. Only this program links OpenCV; the product
# does not.
find_package(OpenCV QUIET COMPONENTS core imgproc)
if(NOT OpenCV_FOUND)
    message(STATUS "OpenCV not found: bench_filters is not built")
    return()
endif()
add_executable(bench_filters bench_filters.cpp)
target_include_directories(bench_filters PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(bench_filters PRIVATE gk_denoise_plugins ${OpenCV_LIBS})
target_compile_definitions(bench_filters PRIVATE
    GK_BENCH_PLUGIN_DIR="${PROJECT_BINARY_DIR}/${GK_PLUGIN_SUBDIR}")
add_dependencies(bench_filters gk_filter_plugins)
