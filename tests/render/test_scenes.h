// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Small scenes shared by the renderer tests.
#pragma once

#include <cstring>

#include <catch2/catch.hpp>

#include "render/lights/directional_light.h"
#include "render/lights/environment_light.h"
#include "render/procedural_scenes.h"
#include "render/renderer.h"

namespace gk::test {

/// A camera far away with a tiny field of view: every primary ray is nearly
/// parallel to -z, so the path length through an axis-aligned box is known.
inline CameraDesc telephoto_camera(int size)
{
    CameraDesc cam;
    cam.position    = Vec3(0, 0, 100);
    cam.target      = Vec3(0, 0, 0);
    cam.fov_degrees = 0.2f;
    cam.width = cam.height = size;
    return cam;
}

inline SceneDesc homogeneous_box_scene(float sigma_t, const RGB& albedo, float g)
{
    SceneDesc d;
    d.name                 = "test-homogeneous";
    d.camera               = telephoto_camera(4);
    d.medium.type          = "homogeneous";
    d.medium.bounds        = Box3(Vec3(-1), Vec3(1));
    d.medium.density       = 1;
    d.medium.density_scale = sigma_t;
    d.medium.albedo        = albedo;
    d.medium.g             = g;
    d.lights               = {std::make_shared<EnvironmentLight>(RGB(1))};
    d.render.spp           = 64;
    return d;
}

/// A float grid with constant `value` on voxels [lo, hi]^3 and voxel size `voxel`.
inline openvdb::FloatGrid::Ptr constant_cube_grid(int lo, int hi, float voxel,
                                                  float value)
{
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    grid->fill(openvdb::CoordBBox(openvdb::Coord(lo), openvdb::Coord(hi)), value, true);
    return grid;
}

/// Two renders of the same expectation agree in every pixel and channel to
/// within 5 standard errors of their difference.
inline void require_films_agree(const Film& a, const Film& b)
{
    REQUIRE(a.pixels() == b.pixels());
    for (size_t p = 0; p < a.pixels(); ++p)
        for (int c = 0; c < 3; ++c) {
            double se =
                std::sqrt(a.value(Aov::variance, p, c) + b.value(Aov::variance, p, c));
            INFO("pixel " << p << " channel " << c);
            REQUIRE(std::abs(a.value(Aov::beauty, p, c) - b.value(Aov::beauty, p, c)) <=
                    5 * se + 1e-4);
        }
}

/// Whether two float planes are equal bit for bit.
inline bool same_bits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() &&
           std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

inline double film_mean(const std::vector<float>& rgba, int channel)
{
    double sum = 0;
    size_t n   = rgba.size() / 4;
    for (size_t p = 0; p < n; ++p)
        sum += rgba[4 * p + channel];
    return sum / double(n);
}

} // namespace gk::test
