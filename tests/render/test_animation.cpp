// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Shots: keyed values, frames of a scene, and the motion AOVs checked against
// the pinhole projection worked out by hand.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "render/keyframes.h"
#include "render/rng.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

constexpr float kFov = 40; // degrees, across the shorter (here: either) axis

/// A camera at (0, 0, 5) that turns about its own centre (a pan) by
/// `degrees_per_frame` to the left each frame, keyed at frames 0, 1 and 2.
SceneDesc panning_shot(float degrees_per_frame, int size)
{
    SceneDesc d          = homogeneous_box_scene(2.0f, RGB(0.8f), 0.0f);
    d.camera.position    = Vec3(0, 0, 5);
    d.camera.target      = Vec3(0, 0, 0);
    d.camera.fov_degrees = kFov;
    d.camera.width       = size;
    d.camera.height      = size;
    d.render.spp         = 4;
    for (int frame = 0; frame <= 2; ++frame) {
        const float a = (frame - 1) * degrees_per_frame * kPi / 180;
        d.camera_keys.position.add(frame, d.camera.position);
        d.camera_keys.target.add(frame, d.camera.position +
                                            Vec3(-std::sin(a), 0, -std::cos(a)) * 5);
        d.camera_keys.up.add(frame, Vec3(0, 1, 0));
        d.camera_keys.fov_degrees.add(frame, kFov);
    }
    return d;
}

/// Only the noise-free layers: the motion AOVs come from the surface probe.
RenderOptions probe_only()
{
    RenderOptions o{0, false};
    o.guides          = false;
    o.noise_free_only = true;
    return o;
}

float motion(const Film& film, Aov layer, int x, int y, int axis)
{
    return film.value(layer, film.index(x, y), axis);
}

/// Where a camera at the origin looking down -z and turned left by `degrees`
/// sees direction `d`, in raster x: rotate d into its frame, then the pinhole.
float raster_x_after_pan(const Vec3& d, float degrees, int size)
{
    const float a = degrees * kPi / 180, c = std::cos(a), s = std::sin(a);
    // The camera's right and forward after turning left by a about +y.
    const Vec3 right(c, 0, -s), forward(-s, 0, -c);
    const float sx = (d ^ right) / (d ^ forward);
    return 0.5f * size * (1 + sx / std::tan(0.5f * kFov * kPi / 180));
}

} // namespace

TEST_CASE("keyed values are linear between keys and held outside them")
{
    Keyframes<float> k;
    k.add(1, 10);
    k.add(3, 30);
    k.add(4, 0);
    CHECK(k.at(-5) == 10);
    CHECK(k.at(2) == Approx(20));
    CHECK(k.at(3.5) == Approx(15));
    CHECK(k.at(4) == 0);
    CHECK(k.at(100) == 0);
    CHECK(Keyframes<float>(7).at(3) == 7);
}

TEST_CASE("a keyed value's search equals a scan of its keys, on keys and between them")
{
    // The naive reference: the last key at or before the frame and the next.
    Keyframes<float> k;
    std::vector<std::pair<double, float>> keys;
    Rng rng(5, 6);
    double frame = -3;
    for (int i = 0; i < 200; ++i) {
        frame += 0.25 + 2 * rng.uniform();
        keys.push_back({frame, 10 * rng.uniform() - 5});
        k.add(keys.back().first, keys.back().second);
    }
    auto scan = [&](double f) {
        if (f <= keys.front().first) return keys.front().second;
        for (size_t i = 1; i < keys.size(); ++i)
            if (f < keys[i].first) {
                const float t =
                    float((f - keys[i - 1].first) / (keys[i].first - keys[i - 1].first));
                return keys[i - 1].second + (keys[i].second - keys[i - 1].second) * t;
            }
        return keys.back().second;
    };
    for (const auto& key : keys)
        REQUIRE(k.at(key.first) == scan(key.first));
    for (int i = 0; i < 5000; ++i) {
        const double f = -10 + (frame + 20) * rng.uniform();
        REQUIRE(k.at(f) == scan(f));
    }
}

TEST_CASE("a camera pan by a known angle gives the analytic pixel motion")
{
    const int size    = 33;
    const float angle = 2.0f;
    SceneDesc shot    = panning_shot(angle, size);
    const Scene scene = make_frame_scene(shot, 1);
    REQUIRE(scene.neighbours.size() == 2);
    const Film film = render(scene, probe_only());
    // A pan moves every point by the same amount whatever its depth: the
    // centre pixel sees the box, a corner sees the sky.
    const int c = size / 2;
    REQUIRE(film.value(Aov::mask, film.index(c, c)) == 1);
    REQUIRE(film.value(Aov::mask, film.index(0, 0)) == 0);
    for (auto [x, y] : {std::pair{c, c}, {0, 0}, {5, c}, {c, 30}}) {
        const Vec3 d = scene.camera.generate_ray(x + 0.5f, y + 0.5f).direction;
        INFO("pixel " << x << "," << y);
        // The next frame turns the camera left by `angle`, the previous right.
        CHECK(x + 0.5f + motion(film, Aov::motion_next, x, y, 0) ==
              Approx(raster_x_after_pan(d, angle, size)).margin(0.02));
        CHECK(x + 0.5f + motion(film, Aov::motion_prev, x, y, 0) ==
              Approx(raster_x_after_pan(d, -angle, size)).margin(0.02));
    }
    // At the centre: tan(2 deg) / tan(20 deg) * 16.5 pixels, to the right.
    CHECK(motion(film, Aov::motion_next, c, c, 0) ==
          Approx(std::tan(angle * kPi / 180) / std::tan(kFov / 2 * kPi / 180) * size / 2)
              .margin(0.02));
    CHECK(std::abs(motion(film, Aov::motion_next, c, c, 1)) < 0.01);
}

TEST_CASE("a point of a moving medium moves with it")
{
    const int size        = 33;
    SceneDesc shot        = panning_shot(0.0f, size); // a still camera
    shot.medium.type      = "vdb";
    shot.medium.grid_data = constant_cube_grid(-32, 31, 1.0f / 32, 1.0f);
    for (int frame = 0; frame <= 2; ++frame) {
        shot.medium.transform_keys.translate.add(frame, Vec3(0.1f * frame, 0, 0));
        shot.medium.transform_keys.rotate.add(frame, Vec3(0));
        shot.medium.transform_keys.scale.add(frame, Vec3(1));
    }
    const Scene scene = make_frame_scene(shot, 1);
    const Film film   = render(scene, probe_only());
    const int c       = size / 2;
    const size_t p    = film.index(c, c);
    REQUIRE(film.value(Aov::mask, p) == 1);
    // The surface point moves 0.1 along +x; the pinhole at z = 5 sees a
    // point at x' = size/2 (1 + (x / (5 - z)) / tan(fov/2)). (Differences of
    // projections: the position is the mean of jittered samples, not the
    // pixel centre's.)
    const Vec3 now(film.value(Aov::position, p, 0), film.value(Aov::position, p, 1),
                   film.value(Aov::position, p, 2));
    REQUIRE(now.z == Approx(31.5f / 32).margin(0.03)); // its front face
    auto raster_x = [&](const Vec3& q) {
        return 0.5f * size * (1 + q.x / (5 - q.z) / std::tan(kFov / 2 * kPi / 180));
    };
    CHECK(motion(film, Aov::motion_next, c, c, 0) ==
          Approx(raster_x(now + Vec3(0.1f, 0, 0)) - raster_x(now)).margin(0.01));
    CHECK(motion(film, Aov::motion_prev, c, c, 0) ==
          Approx(raster_x(now - Vec3(0.1f, 0, 0)) - raster_x(now)).margin(0.01));
    // The sky does not move with the medium.
    CHECK(std::abs(motion(film, Aov::motion_next, 0, 0, 0)) < 1e-4);
}

TEST_CASE("a static medium under an orbiting camera reprojects onto itself")
{
    // The still cloud seen from a camera orbiting it by 5 degrees a frame.
    SceneDesc shot    = builtin_scene("cloud", 48);
    shot.camera.width = shot.camera.height = 64;
    shot.render.spp                        = 4;
    const Vec3 start                       = shot.camera.position - shot.camera.target;
    for (int frame = 0; frame <= 2; ++frame) {
        const float a = frame * 5 * kPi / 180;
        shot.camera_keys.position.add(
            frame, shot.camera.target +
                       Vec3(start.z * std::sin(a), start.y, start.z * std::cos(a)));
        shot.camera_keys.target.add(frame, shot.camera.target);
        shot.camera_keys.up.add(frame, shot.camera.up);
        shot.camera_keys.fov_degrees.add(frame, shot.camera.fov_degrees);
    }
    const Film previous = render(make_frame_scene(shot, 0), probe_only());
    const Film now      = render(make_frame_scene(shot, 1), probe_only());
    // Where the surface is fully covered in both, the point the motion AOV
    // points at in the previous frame (interpolated between its four nearest
    // pixel centres) is the same world point, to a fraction of a pixel's
    // footprint (0.036 world units at the cloud).
    auto covered = [](const Film& f, int x, int y) {
        return x >= 0 && y >= 0 && x < f.width && y < f.height &&
               f.value(Aov::mask, f.index(x, y)) == 1;
    };
    auto position = [](const Film& f, size_t p) {
        return Vec3(f.value(Aov::position, p, 0), f.value(Aov::position, p, 1),
                    f.value(Aov::position, p, 2));
    };
    std::vector<float> moved, unmoved;
    for (int y = 0; y < now.height; ++y)
        for (int x = 0; x < now.width; ++x) {
            const size_t p = now.index(x, y);
            const float qx = x + now.value(Aov::motion_prev, p, 0);
            const float qy = y + now.value(Aov::motion_prev, p, 1);
            const int x0 = int(std::floor(qx)), y0 = int(std::floor(qy));
            if (!covered(now, x, y) || !covered(previous, x, y) ||
                !covered(previous, x0, y0) || !covered(previous, x0 + 1, y0) ||
                !covered(previous, x0, y0 + 1) || !covered(previous, x0 + 1, y0 + 1))
                continue;
            const float tx = qx - x0, ty = qy - y0;
            const Vec3 then = (position(previous, previous.index(x0, y0)) * (1 - tx) +
                               position(previous, previous.index(x0 + 1, y0)) * tx) *
                                  (1 - ty) +
                              (position(previous, previous.index(x0, y0 + 1)) * (1 - tx) +
                               position(previous, previous.index(x0 + 1, y0 + 1)) * tx) *
                                  ty;
            moved.push_back((position(now, p) - then).length());
            unmoved.push_back((position(now, p) - position(previous, p)).length());
        }
    REQUIRE(moved.size() > 300);
    auto median = [](std::vector<float> v) {
        std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    INFO("median world distance: reprojected " << median(moved) << ", same pixel "
                                               << median(unmoved));
    CHECK(median(moved) < 0.02f);
    CHECK(median(moved) < 0.35f * median(unmoved));
}

TEST_CASE("frames of a still are independent noise, each from its own number")
{
    SceneDesc d     = homogeneous_box_scene(1.0f, RGB(0.9f), 0.3f);
    const Scene one = make_frame_scene(d, 1);
    const Scene two = make_frame_scene(d, 2);
    CHECK(one.render.seed != two.render.seed);
    CHECK(make_frame_scene(d, 2).render.seed == two.render.seed);
    RenderOptions options{0, false};
    options.guides = false;
    const Film a = render(one, options), b = render(two, options);
    int differ = 0;
    for (size_t p = 0; p < a.pixels(); ++p)
        differ += a.value(Aov::beauty, p) != b.value(Aov::beauty, p);
    CHECK(differ == int(a.pixels()));
    require_films_agree(a, b); // the same expectation
}

TEST_CASE("a shot's scene file keys its camera, medium and lights")
{
    std::ofstream("test_anim_shot.json") << R"({
  "camera": {"fov": 30, "keys": [
      {"frame": 1, "position": [0, 0, 4]},
      {"frame": 11, "position": [2, 0, 4], "fov": 50}]},
  "medium": {"vdb": "test_anim_cloud.####.vdb",
             "transform": {"keys": [{"frame": 1, "translate": [0, 0, 0]},
                                    {"frame": 5, "translate": [1, 0, 0], "rotate": [0, 90, 0]}]}},
  "lights": [{"type": "directional", "direction": [
      {"frame": 1, "value": [0, -1, 0]}, {"frame": 3, "value": [1, 0, 0]}]}],
  "render": {"frames": "1-11"}
})";
    const SceneDesc shot = load_scene_file("test_anim_shot.json");
    REQUIRE(shot.animated());
    CHECK(shot.render.frames == "1-11");
    const SceneDesc mid = scene_at_frame(shot, 6);
    CHECK(mid.camera.position.x == Approx(1));
    CHECK(mid.camera.fov_degrees == Approx(40));
    CHECK(mid.medium.vdb_path == "test_anim_cloud.0006.vdb");
    CHECK(mid.medium.transform.translation().x == Approx(1)); // held after frame 5
    CHECK(scene_at_frame(shot, 3).medium.transform.translation().x == Approx(0.5f));
    const auto sun = std::dynamic_pointer_cast<const DirectionalLight>(
        scene_at_frame(shot, 2).lights.at(0));
    REQUIRE(sun);
    CHECK(sun->direction().x == Approx(std::sqrt(0.5f))); // renormalised halfway
    CHECK(sun->direction().y == Approx(-std::sqrt(0.5f)));
    CHECK_FALSE(scene_at_frame(shot, 2).animated());
}

TEST_CASE("bad keys are errors naming the key")
{
    auto error_of = [](const std::string& text) {
        std::ofstream("test_anim_bad.json") << text;
        try {
            load_scene_file("test_anim_bad.json");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK_THAT(error_of(R"({"medium": {"vdb": "x.vdb"}, "camera": {"keys": [
        {"frame": 2, "position": [0, 0, 4]}, {"frame": 1, "position": [1, 0, 4]}]}})"),
               Catch::Contains("camera.keys[1].frame") && Catch::Contains("after"));
    CHECK_THAT(error_of(R"({"medium": {"vdb": "x.vdb"}, "camera": {"keys": [
        {"position": [0, 0, 4]}]}})"),
               Catch::Contains("camera.keys[0].frame") && Catch::Contains("required"));
    CHECK_THAT(error_of(R"({"medium": {"vdb": "x.vdb"}, "lights": [{"type": "directional",
        "direction": [{"frame": 1, "value": [0, -1, 0]}, {"frame": 2, "value": [0, 1, 0]}]}]})"),
               Catch::Contains("lights[0].direction") && Catch::Contains("opposite"));
    CHECK_THAT(error_of(R"({"medium": {"vdb": "x.vdb", "transform": {"keys": [
        {"frame": 1, "scale": 0}]}}})"),
               Catch::Contains("medium.transform.keys[0]") &&
                   Catch::Contains("singular"));
    CHECK_THAT(error_of(R"({"medium": {"vdb": "x.vdb"}, "camera": {"keys": [
        {"frame": 1, "position": [0, 0, 0]}]}})"),
               Catch::Contains("camera.keys[0]") && Catch::Contains("coincide"));
}
