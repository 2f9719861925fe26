# Benchmarks are programs, not tests: run them by hand and record the medians
# in docs/benchmarks.md together with the command line.
foreach(dir render denoise)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
        add_subdirectory(${dir})
    endif()
endforeach()
