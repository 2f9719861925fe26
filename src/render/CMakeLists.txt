# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# gk_render: the volumetric path tracer behind gkrender.
add_library(gk_render STATIC
    aov_output.cpp camera.cpp half_render.cpp sample_sums.cpp sample_sums_file.cpp deep_output.cpp density_grid.cpp vdb_file_check.cpp film.cpp grid_medium.cpp
    environment_map.cpp exr_camera.cpp guides.cpp lights/directional_light.cpp lights/environment_light.cpp memory_estimate.cpp noise.cpp pixel_filter.cpp procedural_scenes.cpp renderer.cpp scene.cpp surface_mask.cpp)
target_include_directories(gk_render PUBLIC ${PROJECT_SOURCE_DIR}/src ${NANOVDB_INCLUDE_DIR})
target_link_libraries(gk_render PUBLIC gk_common OpenVDB::openvdb OpenImageIO::OpenImageIO
                                       OpenEXR::OpenEXR Imath::Imath TBB::tbb nlohmann_json::nlohmann_json)
