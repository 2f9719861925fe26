# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Filter plugins: one MODULE per filter under plugins/NAME/, loaded by
# src/denoise/plugin_host.cpp from ${GK_PLUGIN_SUBDIR}.
#
# Render farms mix CPU generations, so each plugin is built several times:
#   NAME.so             with the project's baseline -march=${GK_ISA};
#   NAME.x86-64-v3.so   with -march=x86-64-v3 (AVX2, FMA: 8-wide vectors);
#   NAME.x86-64-v4.so   with -march=x86-64-v4 (AVX-512: 16-wide vectors),
# and the host loads the best build the CPU runs ($GKDENOISE_ISA caps it).
#
# Why separate modules rather than several object files in one: OIIO's simd.h and
# fmath.h are inline header code. Compiled twice with different -march into
# one binary, each inline function exists in two versions under one mangled
# name, the linker keeps just one of them (the ODR says they are the same),
# and the baseline code may end up calling the AVX2 copy: SIGILL on an old
# CPU. Separate modules, with hidden visibility and dlopen(RTLD_LOCAL), keep
# each module's copies private to it.
set(GK_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/${GK_PLUGIN_SUBDIR})
add_custom_target(gk_filter_plugins)

# Variants above the baseline only: one at or below GK_ISA is pointless, and
# with "native" harmful (the host would prefer it over the native build).
set(GK_PLUGIN_VARIANTS "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT GK_ISA STREQUAL "native")
    if(NOT GK_ISA MATCHES "x86-64-v[34]")
        list(APPEND GK_PLUGIN_VARIANTS x86-64-v3)
    endif()
    if(NOT GK_ISA MATCHES "x86-64-v4")
        list(APPEND GK_PLUGIN_VARIANTS x86-64-v4)
    endif()
endif()
# tests/denoise checks code of the plugins' headers at the same levels.
set(GK_PLUGIN_VARIANTS ${GK_PLUGIN_VARIANTS} PARENT_SCOPE)

# One module file: no "lib" prefix, only the entry point exported.
function(gk_add_filter_module target output_name march)
    add_library(${target} MODULE ${ARGN})
    set_target_properties(${target} PROPERTIES
        PREFIX ""
        OUTPUT_NAME ${output_name}
        LIBRARY_OUTPUT_DIRECTORY ${GK_PLUGIN_OUTPUT_DIR}
        CXX_VISIBILITY_PRESET hidden
        VISIBILITY_INLINES_HIDDEN ON)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                 ${PROJECT_SOURCE_DIR}/include)
    if(march)
        # Comes after the global -march=${GK_ISA}, so it wins.
        target_compile_options(${target} PRIVATE -march=${march})
    endif()
    target_link_libraries(${target} PRIVATE OpenImageIO::OpenImageIO_Util)
    # A missing symbol fails the build, not a dlopen. Not with clang's
    # sanitizers or fuzzer coverage, whose runtimes the executable provides.
    if(NOT ((GK_SANITIZE OR GK_FUZZ) AND CMAKE_CXX_COMPILER_ID MATCHES "Clang"))
        target_link_options(${target} PRIVATE -Wl,--no-undefined)
    endif()
    install(TARGETS ${target} LIBRARY DESTINATION ${GK_PLUGIN_SUBDIR})
    add_dependencies(gk_filter_plugins ${target})
endfunction()

# gk_add_filter_plugin(NAME SOURCES...): NAME.so, plus NAME.<variant>.so each.
function(gk_add_filter_plugin name)
    gk_add_filter_module(gk_filter_${name} ${name} "" ${ARGN})
    foreach(isa ${GK_PLUGIN_VARIANTS})
        string(REPLACE "x86-64-" "" level ${isa})
        gk_add_filter_module(gk_filter_${name}_${level} ${name}.${isa} ${isa} ${ARGN})
        if(isa STREQUAL "x86-64-v4")
            # GCC 12's own avx512fintrin.h trips -Wuninitialized on its
            # _mm512_undefined_* idiom (GCC bug 105593), not on our code.
            target_compile_options(gk_filter_${name}_${level} PRIVATE
                                   -Wno-uninitialized -Wno-maybe-uninitialized)
        endif()
    endforeach()
endfunction()

gk_add_filter_plugin(bilateral bilateral/bilateral.cpp)
gk_add_filter_plugin(extbilateral extbilateral/extbilateral.cpp)
gk_add_filter_plugin(trilateral trilateral/trilateral.cpp)
gk_add_filter_plugin(gradient gradient/gradient.cpp)
gk_add_filter_plugin(volume volume/volume.cpp)
