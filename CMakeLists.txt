# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
cmake_minimum_required(VERSION 3.20)
project(gkdenoise VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Gradient-kernel denoising of path-traced participating media")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Render farms mix CPU generations: the default build runs on any x86-64.
# GK_ISA raises the baseline of everything (e.g. x86-64-v3 or native) for a
# farm known to be homogeneous. The filter plugins are additionally built in an
# x86-64-v3 (AVX2+FMA) variant that the host picks at run time, see
# plugins/CMakeLists.txt.
set(GK_ISA "x86-64" CACHE STRING "Baseline -march for all code (x86-64, x86-64-v2, x86-64-v3, x86-64-v4)")
option(GK_BUILD_TESTS "Build the Catch2 test suite" ON)
option(GK_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(GK_BUILD_DENOISER "Build gkdenoise and its filter plugins" ON)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_compile_options(-march=${GK_ISA})
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# AddressSanitizer + UndefinedBehaviorSanitizer for everything, plugins
# included; scripts/test runs the suite with it in build-sanitize/.
option(GK_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(GK_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer targets (tests/fuzz, clang only): every library is instrumented
# for coverage so that the fuzzer can steer into it.
option(GK_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(GK_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)
# Same relative layout in the build tree as in an install, so the programs find
# their plugins and the shipped OCIO config relative to their own location.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(GK_PLUGIN_SUBDIR lib/gkdenoise/plugins)
set(GK_DATA_SUBDIR share/gkdenoise)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# --- Dependencies: Debian 12 packages ---------------------------------------
# OpenVDB ships a FindOpenVDB.cmake, not a package config: find its folder
# (Debian: /usr/lib/<multiarch>/cmake/OpenVDB).
find_path(GK_OPENVDB_CMAKE_DIR FindOpenVDB.cmake
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB
                /usr/local/lib/cmake/OpenVDB /usr/lib/cmake/OpenVDB
          PATH_SUFFIXES lib/cmake/OpenVDB)
list(APPEND CMAKE_MODULE_PATH ${GK_OPENVDB_CMAKE_DIR})
find_package(OpenImageIO 2.4 CONFIG REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
find_package(Threads REQUIRED)
find_path(NANOVDB_INCLUDE_DIR nanovdb/NanoVDB.h REQUIRED)

configure_file(src/common/version.h.in ${PROJECT_BINARY_DIR}/generated/gk/version.h)

add_subdirectory(src)
if(GK_BUILD_DENOISER)
    add_subdirectory(plugins)
endif()
if(GK_BUILD_TESTS)
    include(CTest)
    enable_testing()
    add_subdirectory(tests)
endif()
if(GK_BUILD_BENCH)
    add_subdirectory(bench)
endif()

install(DIRECTORY config/ocio/ DESTINATION ${GK_DATA_SUBDIR}/ocio)
include(cmake/PluginSdk.cmake)
