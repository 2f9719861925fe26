# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# The gkdenoise command-line stack machine as a library, so tests can drive it
# without a process; src/tools/gkdenoise.cpp is a thin main over it.
add_library(gk_cli STATIC command_line.cpp commands.cpp session.cpp)
target_link_libraries(gk_cli PUBLIC gk_denoise gk_common OpenImageIO::OpenImageIO)

# The build tree mirrors an install (bin/, lib/, share/), so build/bin/gkdenoise
# finds the shipped OCIO config at ../share/gkdenoise/ocio like an installed one.
file(GLOB gk_ocio_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/ocio/*)
foreach(file ${gk_ocio_files})
    get_filename_component(name ${file} NAME)
    configure_file(${file} ${PROJECT_BINARY_DIR}/${GK_DATA_SUBDIR}/ocio/${name} COPYONLY)
endforeach()
