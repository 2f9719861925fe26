# Filter plugins: one MODULE per filter under plugins/NAME/, loaded by
# src/denoise/plugin_host.cpp from ${GK_PLUGIN_SUBDIR}.
#
# Render farms mix CPU generations, so each plugin is built twice:
#   NAME.so             with the project's baseline -march=${GK_ISA};
#   NAME.x86-64-v3.so   with -march=x86-64-v3 (AVX2, FMA, F16C),
# and the host loads the variant only on a CPU that has AVX2 and FMA.
#
# Why two modules rather than two object files in one: OIIO's simd.h and
# fmath.h are inline header code. Compiled twice with different -march into
# one binary, each inline function exists in two versions under one mangled
# name, the linker keeps just one of them (the ODR says they are the same),
# and the baseline code may end up calling the AVX2 copy: SIGILL on an old
# CPU. Separate modules, with hidden visibility and dlopen(RTLD_LOCAL), keep
# each module's copies private to it.
set(GK_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/${GK_PLUGIN_SUBDIR})
add_custom_target(gk_filter_plugins)

# The variant is pointless when the baseline is already v3 or better, and
# harmful for "native" (the host would prefer the v3 build over it).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT GK_ISA MATCHES "x86-64-v[34]|native")
    set(GK_BUILD_V3_PLUGINS ON)
else()
    set(GK_BUILD_V3_PLUGINS OFF)
endif()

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
    target_link_options(${target} PRIVATE -Wl,--no-undefined)
    install(TARGETS ${target} LIBRARY DESTINATION ${GK_PLUGIN_SUBDIR})
    add_dependencies(gk_filter_plugins ${target})
endfunction()

# gk_add_filter_plugin(NAME SOURCES...): NAME.so, plus NAME.x86-64-v3.so.
function(gk_add_filter_plugin name)
    gk_add_filter_module(gk_filter_${name} ${name} "" ${ARGN})
    if(GK_BUILD_V3_PLUGINS)
        gk_add_filter_module(gk_filter_${name}_v3 ${name}.x86-64-v3 x86-64-v3 ${ARGN})
    endif()
endfunction()

gk_add_filter_plugin(bilateral bilateral/bilateral.cpp)
gk_add_filter_plugin(extbilateral extbilateral/extbilateral.cpp)
gk_add_filter_plugin(trilateral trilateral/trilateral.cpp)
gk_add_filter_plugin(gradient gradient/gradient.cpp)
