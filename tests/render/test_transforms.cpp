// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Placing a medium and a camera in the world: a medium transform and a
// camera matrix, as Blender's matrix_world gives them, and the field of view
// along either axis.
#include <catch2/catch.hpp>

#include <fstream>

#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

std::string error_of(const std::string& name, const std::string& text)
{
    std::ofstream(name) << text;
    try {
        load_scene_file(name);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

/// A constant cube of density seen through by a telephoto camera along -z.
SceneDesc cube_scene()
{
    SceneDesc d            = homogeneous_box_scene(2.0f, RGB(0.5f), 0.0f);
    d.medium.type          = "vdb";
    d.medium.grid_data     = constant_cube_grid(-8, 8, 0.05f, 1.0f);
    d.medium.density_scale = 2.0f;
    d.render.spp           = 1;
    return d;
}

double mean_of(const Film& film, Aov layer, int channel = 0)
{
    double sum = 0;
    for (size_t p = 0; p < film.pixels(); ++p)
        sum += film.value(layer, p, channel);
    return sum / double(film.pixels());
}

Vec3 rotate_y90(const Vec3& v)
{
    return Affine::rotate(1, 90.0f).direction(v);
}

} // namespace

TEST_CASE("a medium stretched along the view axis has twice the optical depth")
{
    SceneDesc plain = cube_scene(), stretched = cube_scene();
    stretched.medium.transform = Affine::scale(Vec3(1, 1, 2));
    const Film a               = render(make_scene(plain), RenderOptions{0, false});
    const Film b               = render(make_scene(stretched), RenderOptions{0, false});
    REQUIRE(mean_of(a, Aov::optical_depth) > 0.5);
    // Beer-Lambert along a path twice as long through the same density.
    for (size_t p = 0; p < a.pixels(); ++p)
        REQUIRE(b.value(Aov::optical_depth, p) ==
                Approx(2.0 * a.value(Aov::optical_depth, p)).epsilon(2e-3));
}

TEST_CASE("a rotated medium seen by a camera rotated with it gives the same mask and "
          "depth, and a rotated gradient")
{
    SceneDesc a    = builtin_scene("cloud");
    a.camera.width = a.camera.height = 24;
    a.render.spp                     = 2;
    a.render.max_depth               = 2;
    SceneDesc b                      = a;
    b.medium.transform =
        Affine::translate(Vec3(0.5f, -0.25f, 1.0f)) * Affine::rotate(1, 90);
    auto place        = [&](const Vec3& p) { return b.medium.transform.point(p); };
    b.camera.position = place(a.camera.position);
    b.camera.target   = place(a.camera.target);
    b.camera.up       = rotate_y90(a.camera.up);
    for (auto& light : b.lights)
        if (auto sun = std::dynamic_pointer_cast<const DirectionalLight>(light))
            light = std::make_shared<DirectionalLight>(rotate_y90(sun->direction()),
                                                       sun->irradiance());
    RenderOptions options{0, false};
    options.guides = false;
    const Film fa = render(make_scene(a), options), fb = render(make_scene(b), options);
    REQUIRE(mean_of(fa, Aov::mask) > 0.2);
    double mask_diff = 0, depth_diff = 0, gradient_diff = 0;
    size_t both = 0;
    for (size_t p = 0; p < fa.pixels(); ++p) {
        mask_diff += std::abs(fa.value(Aov::mask, p) - fb.value(Aov::mask, p));
        if (fa.value(Aov::mask, p) < 1 || fb.value(Aov::mask, p) < 1) continue;
        ++both;
        depth_diff += std::abs(fa.value(Aov::depth, p) - fb.value(Aov::depth, p));
        const Vec3 ga(fa.at(Aov::gradient, p)[0], fa.at(Aov::gradient, p)[1],
                      fa.at(Aov::gradient, p)[2]);
        const Vec3 gb(fb.at(Aov::gradient, p)[0], fb.at(Aov::gradient, p)[1],
                      fb.at(Aov::gradient, p)[2]);
        gradient_diff += (rotate_y90(ga) - gb).length();
    }
    REQUIRE(both > 50);
    CHECK(mask_diff / double(fa.pixels()) < 0.01);
    CHECK(depth_diff / double(both) < 1e-3);
    CHECK(gradient_diff / double(both) < 1e-2);
}

TEST_CASE("a medium transform and a camera matrix are read as written")
{
    std::ofstream("test_transform.json") << R"({
  "camera": {"matrix": [[1, 0, 0, 2], [0, 0, -1, -5], [0, 1, 0, 1], [0, 0, 0, 1]],
             "fov": 39.6, "fov_axis": "longer"},
  "medium": {"vdb": "cloud.vdb", "transform": {"translate": [1, 2, 3], "rotate": [90, 0, 0],
             "scale": 2}}
})";
    const SceneDesc d = load_scene_file("test_transform.json");
    // Blender's camera looks down its local -Z, +Y up: here world +Y, up +Z.
    CHECK(d.camera.position == Vec3(2, -5, 1));
    CHECK(d.camera.target.x == Approx(2));
    CHECK(d.camera.target.y == Approx(-4));
    CHECK(d.camera.target.z == Approx(1));
    CHECK(d.camera.up.z == Approx(1));
    CHECK(d.camera.fov_axis == FovAxis::longer);
    const Affine expected =
        Affine::translate(Vec3(1, 2, 3)) * Affine::rotate(0, 90) * Affine::scale(Vec3(2));
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            CHECK(d.medium.transform.m[size_t(r)][size_t(c)] ==
                  Approx(expected.m[size_t(r)][size_t(c)]).margin(1e-6));
    // +Y rotated 90 degrees about X is +Z, then scaled and moved.
    CHECK(d.medium.transform.point(Vec3(0, 1, 0)).z == Approx(5.0f));
}

TEST_CASE("a bad transform or camera matrix is an error naming the key")
{
    CHECK_THAT(
        error_of(
            "t_both.json",
            R"({"camera": {"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]], "position": [0,0,1]}, "medium": {"vdb": "x.vdb"}})"),
        Catch::Contains("camera.matrix") && Catch::Contains("not both"));
    CHECK_THAT(
        error_of(
            "t_rows.json",
            R"({"medium": {"vdb": "x.vdb", "transform": {"matrix": [[1,0,0],[0,1,0],[0,0,1]]}}})"),
        Catch::Contains("medium.transform.matrix") && Catch::Contains("4 rows of 4"));
    CHECK_THAT(
        error_of("t_singular.json",
                 R"({"medium": {"vdb": "x.vdb", "transform": {"scale": [1, 0, 1]}}})"),
        Catch::Contains("singular"));
    CHECK_THAT(
        error_of("t_homogeneous.json",
                 R"({"medium": {"type": "homogeneous", "transform": {"scale": 2}}})"),
        Catch::Contains("is for vdb media"));
    CHECK_THAT(
        error_of("t_axis.json",
                 R"({"camera": {"fov_axis": "horizontl"}, "medium": {"vdb": "x.vdb"}})"),
        Catch::Contains("camera.fov_axis") &&
            Catch::Contains("did you mean 'horizontal'"));
}

TEST_CASE("the field of view spans the axis the camera is told")
{
    CameraDesc desc;
    desc.position        = Vec3(0, 0, 0);
    desc.target          = Vec3(0, 0, -1);
    desc.fov_degrees     = 60;
    desc.width           = 200;
    desc.height          = 100;
    const float tan_half = std::tan(30.0f * kPi / 180.0f);
    auto slope_x         = [&](FovAxis axis) {
        desc.fov_axis = axis;
        const Ray ray = PerspectiveCamera(desc).generate_ray(200, 50); // right edge
        return ray.direction.x / -ray.direction.z;
    };
    auto slope_y = [&](FovAxis axis) {
        desc.fov_axis = axis;
        const Ray ray = PerspectiveCamera(desc).generate_ray(100, 0); // top edge
        return ray.direction.y / -ray.direction.z;
    };
    CHECK(slope_x(FovAxis::horizontal) == Approx(tan_half));
    CHECK(slope_x(FovAxis::longer) == Approx(tan_half));
    CHECK(slope_y(FovAxis::vertical) == Approx(tan_half));
    CHECK(slope_y(FovAxis::shorter) == Approx(tan_half));
    CHECK(slope_x(FovAxis::shorter) == Approx(2 * tan_half));
}
