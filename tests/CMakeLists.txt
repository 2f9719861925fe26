# Catch2 2.13 (Debian's catch2 package ships the single header).
find_package(Catch2 2 REQUIRED)
add_library(gk_catch_main OBJECT catch_main.cpp)
target_link_libraries(gk_catch_main PUBLIC Catch2::Catch2)

# One folder per library under src/, mirroring it.
foreach(dir render denoise cli)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
        add_subdirectory(${dir})
    endif()
endforeach()
