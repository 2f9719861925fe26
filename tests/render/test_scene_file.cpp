// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Scene files: keys read as written, and clear errors for bad input.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <openvdb/io/File.h>

#include "render/lights/directional_light.h"
#include "render/lights/environment_light.h"
#include "render/medium.h"
#include "render/procedural_scenes.h"
#include "test_scenes.h"

using namespace gk;

namespace {

std::string write_file(const std::string& name, const std::string& text)
{
    std::ofstream(name) << text;
    return name;
}

std::string error_of(const std::string& path)
{
    try {
        load_scene_file(path);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

const char* kValidScene = R"({
  "camera": {"position": [0, 0.3, 3.2], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 35, "resolution": [64, 48]},
  "medium": {"vdb": "test_scene_cube.vdb", "grid": "density", "density_scale": 12, "albedo": [0.9, 0.8, 0.7], "g": 0.3},
  "lights": [
    {"type": "directional", "direction": [0, -2, 0], "irradiance": [3.0, 2.9, 2.7]},
    {"type": "environment", "radiance": [0.25, 0.3, 0.4]}
  ],
  "render": {"spp": 5, "max_depth": 77, "seed": 9, "background": "transparent"}
})";

void write_cube_vdb(const std::string& path = "test_scene_cube.vdb")
{
    openvdb::io::File file(path);
    file.write({test::constant_cube_grid(-4, 4, 0.1f, 1.0f)});
    file.close();
}

} // namespace

TEST_CASE("every documented scene key is read as written")
{
    write_cube_vdb();
    SceneDesc d = load_scene_file(write_file("test_scene_valid.json", kValidScene));
    REQUIRE(d.camera.width == 64);
    REQUIRE(d.camera.height == 48);
    REQUIRE(d.camera.fov_degrees == 35);
    REQUIRE(d.camera.position.y == Approx(0.3f));
    REQUIRE(d.medium.density_scale == 12);
    REQUIRE(d.medium.albedo.z == Approx(0.7f));
    REQUIRE(d.medium.g == Approx(0.3f));
    REQUIRE(d.lights.size() == 2);
    auto sun = std::dynamic_pointer_cast<const DirectionalLight>(d.lights[0]);
    auto sky = std::dynamic_pointer_cast<const EnvironmentLight>(d.lights[1]);
    REQUIRE(sun);
    REQUIRE(sun->direction().y == Approx(-1.0f)); // normalised
    REQUIRE(sky);
    REQUIRE(sky->scale().z == Approx(0.4f));
    REQUIRE(d.render.spp == 5);
    REQUIRE(d.render.max_depth == 77);
    REQUIRE(d.render.seed == 9);
    REQUIRE(d.render.transparent);
    Scene scene = make_scene(d); // the VDB path resolves relative to the file
    REQUIRE(std::holds_alternative<GridMedium>(scene.medium));
}

TEST_CASE("a homogeneous medium's bounds are read as written")
{
    // The reader of "bounds" used to keep a reference to a temporary (ASan:
    // stack-use-after-scope), so the key never worked.
    SceneDesc d = load_scene_file(write_file("test_scene_box.json", R"({
  "medium": {"type": "homogeneous", "bounds": [[-1, -2, -3], [4, 5, 6]], "density": 2}
})"));
    CHECK(d.medium.bounds.min == Vec3(-1, -2, -3));
    CHECK(d.medium.bounds.max == Vec3(4, 5, 6));
    CHECK(d.medium.density == 2);
}

TEST_CASE("an unknown key is an error naming its path and the closest key")
{
    std::string text = kValidScene;
    text.replace(text.find("\"albedo\""), 8, "\"albdo\"");
    std::string msg = error_of(write_file("test_scene_typo.json", text));
    REQUIRE_THAT(msg, Catch::Contains("medium.albdo"));
    REQUIRE_THAT(msg, Catch::Contains("did you mean 'albedo'"));
}

TEST_CASE("bad JSON is an error that gives the line")
{
    std::string msg = error_of(write_file(
        "test_scene_bad.json", "{\n  \"camera\": {\n    \"fov\": 40,,\n  }\n}\n"));
    REQUIRE_THAT(msg, Catch::Contains("test_scene_bad.json:3"));
}

TEST_CASE("out-of-range values are errors naming the key and the value")
{
    std::string text = kValidScene;
    text.replace(text.find("\"g\": 0.3"), 8, "\"g\": 1.5");
    std::string msg = error_of(write_file("test_scene_range.json", text));
    REQUIRE_THAT(msg, Catch::Contains("medium.g") && Catch::Contains("1.5"));
}

TEST_CASE("a missing grid is an error listing the grids the file has")
{
    write_cube_vdb();
    std::string text = kValidScene;
    text.replace(text.find("\"grid\": \"density\""), 17, "\"grid\": \"smoke\"");
    SceneDesc d = load_scene_file(write_file("test_scene_grid.json", text));
    try {
        make_scene(d);
        FAIL("make_scene accepted a missing grid");
    } catch (const SceneError& e) {
        REQUIRE_THAT(std::string(e.what()), Catch::Contains("no grid 'smoke'") &&
                                                Catch::Contains("grids: density"));
    }
}

TEST_CASE("a missing scene file is an error naming it")
{
    REQUIRE_THAT(error_of("no_such_scene.json"), Catch::Contains("no_such_scene.json"));
}

TEST_CASE(
    "an environment map is read relative to the scene file and loaded by make_scene")
{
    // Everything in a subdirectory: paths resolve against the scene file's
    // folder, not the working directory.
    OIIO::Filesystem::create_directory("test_scene_dir");
    write_cube_vdb("test_scene_dir/test_scene_cube.vdb");
    OIIO::ImageBuf sky(OIIO::ImageSpec(8, 4, 3, OIIO::TypeDesc::FLOAT));
    const float blue[3] = {0.1f, 0.2f, 0.4f};
    OIIO::ImageBufAlgo::fill(sky, blue);
    REQUIRE(sky.write("test_scene_dir/test_scene_sky.exr"));
    std::string text = kValidScene;
    const std::string constant =
        R"({"type": "environment", "radiance": [0.25, 0.3, 0.4]})";
    const std::string mapped =
        R"({"type": "environment", "map": "test_scene_sky.exr", "radiance": [2, 2, 2]})";
    text.replace(text.find(constant), constant.size(), mapped);
    // The map is found relative to the scene file, and scaled.
    SceneDesc d = load_scene_file(write_file("test_scene_dir/test_scene_map.json", text));
    auto light  = std::dynamic_pointer_cast<const EnvironmentLight>(d.lights.at(1));
    REQUIRE(light);
    REQUIRE(light->has_map());
    REQUIRE(light->escaped_radiance(Vec3(0, 1, 0)).z == Approx(0.8f)); // scale * map

    // A second environment next to a map is a second light, sampled on its own.
    std::string two = text;
    two.replace(two.find(mapped), mapped.size(), mapped + ", " + constant);
    REQUIRE(load_scene_file(write_file("test_scene_dir/test_scene_two_env.json", two))
                .lights.size() == 3);

    // A missing map file is an error naming the key and the file.
    std::string missing        = text;
    const std::string sky_name = "test_scene_sky.exr";
    missing.replace(missing.find(sky_name), sky_name.size(), "no_such_sky.exr");
    REQUIRE_THAT(
        error_of(write_file("test_scene_dir/test_scene_missing_map.json", missing)),
        Catch::Contains("lights[1].map") && Catch::Contains("no_such_sky.exr"));
}

TEST_CASE("a non-finite number in a scene is an error naming the key")
{
    // JSON has no NaN or Inf, but 1e39 reads as an infinite float.
    std::string text         = kValidScene;
    const std::string bright = "[3.0, 2.9, 2.7]";
    text.replace(text.find(bright), bright.size(), "[1e39, 2.9, 2.7]");
    CHECK_THAT(error_of(write_file("test_scene_inf_light.json", text)),
               Catch::Contains("lights[0].irradiance") &&
                   Catch::Contains("must be finite"));
}

TEST_CASE("a grid with a NaN or Inf voxel is refused, naming the voxel")
{
    for (float bad : {std::numeric_limits<float>::quiet_NaN(),
                      std::numeric_limits<float>::infinity()}) {
        auto grid = test::constant_cube_grid(-4, 4, 0.1f, 1.0f);
        grid->tree().setValue(openvdb::Coord(1, 2, 3), bad);
        CHECK_THROWS_WITH(DensityGrid(*grid), Catch::Contains("non-finite density") &&
                                                  Catch::Contains("[1, 2, 3]"));
    }
}

TEST_CASE("a NaN inactive voxel or background is refused: lookups read them too")
{
    const float nan = std::numeric_limits<float>::quiet_NaN();
    auto inactive   = test::constant_cube_grid(-4, 4, 0.1f, 1.0f);
    inactive->tree().setValueOff(openvdb::Coord(2, 2, 2), nan);
    CHECK_THROWS_WITH(DensityGrid(*inactive), Catch::Contains("non-finite density") &&
                                                  Catch::Contains("[2, 2, 2]"));
    for (float background : {nan, -1.0f}) {
        auto grid = openvdb::FloatGrid::create(background);
        grid->fill(openvdb::CoordBBox(openvdb::Coord(-4), openvdb::Coord(4)), 1.0f, true);
        CHECK_THROWS_WITH(DensityGrid(*grid), Catch::Contains("background value") &&
                                                  Catch::Contains("finite number >= 0"));
    }
}

TEST_CASE("a medium too dense to render is refused, not rendered forever")
{
    SceneDesc d            = test::homogeneous_box_scene(1e8f, RGB(0.9f), 0.0f);
    d.medium.density_scale = 1e8f;
    CHECK_THROWS_WITH(make_scene(d), Catch::Contains("mean free paths across") &&
                                         Catch::Contains("density_scale"));
    d.medium.density_scale = 1e5f; // 3.5e5 across: renders
    CHECK_NOTHROW(make_scene(d));
}

TEST_CASE("an exponential step always moves the walk, even below float precision")
{
    Rng rng = Rng::for_sample(1, 0, 0);
    float t = 1e7f;
    for (int i = 0; i < 100; ++i) {
        const float next = exponential_step(t, 1e-12f, rng);
        REQUIRE(next > t);
        t = next;
    }
}

TEST_CASE("a truncated or foreign VDB is refused before OpenVDB reads it")
{
    write_cube_vdb("test_scene_whole.vdb");
    CHECK_NOTHROW(read_density_grid("test_scene_whole.vdb", "density"));
    const auto size = std::filesystem::file_size("test_scene_whole.vdb");
    std::filesystem::copy_file("test_scene_whole.vdb", "test_scene_cut.vdb",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file("test_scene_cut.vdb", size * 6 / 10);
    CHECK_THROWS_WITH(read_density_grid("test_scene_cut.vdb", "density"),
                      Catch::Contains("is truncated") &&
                          Catch::Contains("grid 'density'"));
    std::ofstream("test_scene_junk.vdb") << "not a volume at all, just some text";
    CHECK_THROWS_WITH(read_density_grid("test_scene_junk.vdb", "density"),
                      Catch::Contains("not an OpenVDB file"));
}

TEST_CASE("a fractional resolution, a negative seed and a key given twice are errors")
{
    auto with = [](const std::string& from, const std::string& to) {
        std::string text = kValidScene;
        text.replace(text.find(from), from.size(), to);
        return text;
    };
    CHECK_THAT(
        error_of(write_file("test_scene_res.json", with("[64, 48]", "[31.9, 2.5]"))),
        Catch::Contains("camera.resolution") && Catch::Contains("whole number"));
    CHECK_THAT(
        error_of(write_file("test_scene_seed.json", with("\"seed\": 9", "\"seed\": -1"))),
        Catch::Contains("render.seed") && Catch::Contains("-1"));
    CHECK_THAT(error_of(write_file("test_scene_twice.json",
                                   with("\"fov\": 35", "\"fov\": 35, \"fov\": 50"))),
               Catch::Contains("'fov' is given twice"));
}
