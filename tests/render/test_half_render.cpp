// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A frame's halves traced apart (--sample-half), written, read back and
// joined (--join-halves) give the film of one render of all the samples.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>

#include <unistd.h>

#include "render/half_render.h"
#include "render/renderer.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

/// A small frame of the built-in shot: its motion layers are set too.
SceneDesc small_shot(int spp)
{
    SceneDesc d     = builtin_scene("cloud-anim");
    d.camera.width  = 20;
    d.camera.height = 14;
    d.render.spp    = spp;
    return d;
}

RenderOptions quiet_options()
{
    RenderOptions options;
    options.progress = false;
    options.guides   = false;
    return options;
}

std::string scratch(const char* name)
{
    return std::string("half_render_test_") + std::to_string(::getpid()) + "_" + name;
}

/// Traces half `half` of `scene` and writes it to `path`.
void write_half(const SceneDesc& desc, const Scene& scene, int frame,
                SampleSums::Halves half, const std::string& path)
{
    const SampleSums sums = trace_samples(scene, quiet_options(), half);
    std::string error;
    REQUIRE(
        write_half_sums(sums, half_render_header(desc, scene, frame, sums), path, error));
}

struct Halves {
    std::string a, b;
    ~Halves()
    {
        std::remove(a.c_str());
        std::remove(b.c_str());
    }
};

} // namespace

TEST_CASE("two half renders joined give the one render's film, bit for bit")
{
    for (int spp : {4, 5}) { // an odd count gives the even half one sample more
        INFO("spp " << spp);
        const SceneDesc desc = small_shot(spp);
        const Scene scene    = make_frame_scene(desc, 2);
        Halves files{scratch("a.gkhalf"), scratch("b.gkhalf")};
        write_half(desc, scene, 2, SampleSums::kEven, files.a);
        write_half(desc, scene, 2, SampleSums::kOdd, files.b);
        SampleSums joined;
        std::string error;
        REQUIRE(read_half_renders(files.a, files.b, render_key(desc, scene, 2), joined,
                                  error));
        const Film from_halves = develop(scene, std::move(joined), quiet_options());
        const Film whole       = render(scene, quiet_options());
        REQUIRE(from_halves.samples_per_pixel == whole.samples_per_pixel);
        for (const AovLayer& layer : aov_layers()) {
            INFO("layer " << layer.name);
            REQUIRE(same_bits(from_halves.plane(layer.id), whole.plane(layer.id)));
        }
        // Not vacuous: the frame has light, motion and both halves differ.
        REQUIRE(film_mean(whole.plane(Aov::beauty), 0) > 0);
        REQUIRE(!same_bits(whole.plane(Aov::beauty_a), whole.plane(Aov::beauty_b)));
    }
}

TEST_CASE("a join refuses another image's half, swapped halves and a short file")
{
    const SceneDesc desc = small_shot(4);
    const Scene scene    = make_frame_scene(desc, 1);
    Halves files{scratch("a.gkhalf"), scratch("b.gkhalf")};
    write_half(desc, scene, 1, SampleSums::kEven, files.a);
    write_half(desc, scene, 1, SampleSums::kOdd, files.b);
    const std::string key = render_key(desc, scene, 1);
    SampleSums sums;
    std::string error;

    SECTION("another frame")
    {
        REQUIRE_FALSE(read_half_renders(files.a, files.b,
                                        render_key(desc, make_frame_scene(desc, 3), 3),
                                        sums, error));
        REQUIRE_THAT(error, Catch::Contains("frame is 1, not 3"));
    }
    SECTION("another spp")
    {
        SceneDesc more    = desc;
        more.render.spp   = 8;
        const Scene other = make_frame_scene(more, 1);
        REQUIRE_FALSE(
            read_half_renders(files.a, files.b, render_key(more, other, 1), sums, error));
        REQUIRE_THAT(error, Catch::Contains("spp is 4, not 8"));
    }
    SECTION("the halves swapped")
    {
        REQUIRE_FALSE(read_half_renders(files.b, files.a, key, sums, error));
        REQUIRE_THAT(error, Catch::Contains("is half b, but it is given as half a"));
    }
    SECTION("a truncated half")
    {
        std::ifstream in(files.b, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), {});
        in.close();
        std::ofstream(files.b, std::ios::binary | std::ios::trunc)
            .write(bytes.data(), std::streamsize(bytes.size() - 100));
        REQUIRE_FALSE(read_half_renders(files.a, files.b, key, sums, error));
        REQUIRE_THAT(error, Catch::Contains("is truncated"));
    }
    SECTION("not a half render")
    {
        std::ofstream(files.b) << "GKHALF0";
        REQUIRE_FALSE(read_half_renders(files.a, files.b, key, sums, error));
        REQUIRE_THAT(error, Catch::Contains("does not start with GKHALF01"));
    }
}

TEST_CASE("a half render's file keeps every sum and its attributes exactly")
{
    SampleSums sums;
    sums.width = 3, sums.height = 1;
    sums.pixels.assign(3, PixelSums(0));
    for (size_t p = 0; p < 3; ++p) {
        HalfSums& h = sums.pixels[p].half[1];
        for (int l = 0; l < HalfSums::kLights; ++l)
            for (int c = 0; c < 3; ++c) {
                h.sum[l][c]  = 0.1 * (p + 1) + l + c / 7.0;
                h.sum2[l][c] = 1.0 / (3 + p + l + c);
            }
        h.depth_sum        = 3.25 + p;
        h.motion_sum[1][0] = -2.5;
        h.position_sum[2]  = 1.0f / 3.0f;
        h.gradient_sum[0]  = -0.75f;
        h.samples          = 17;
        h.surface_hits     = int(p);
        h.motion_count[0]  = 5;
    }
    HalfRenderHeader header;
    header.render_key = "scene=test";
    header.width = 3, header.height = 1, header.spp = 34;
    header.half            = SampleSums::kOdd;
    header.attributes      = {{"studio:job", "42"}};
    const std::string path = scratch("roundtrip.gkhalf");
    std::string error;
    REQUIRE(write_half_sums(sums, header, path, error));
    HalfRenderHeader back;
    REQUIRE(read_half_header(path, back, error));
    REQUIRE(back.render_key == header.render_key);
    REQUIRE(back.attributes == header.attributes);
    REQUIRE(back.half == SampleSums::kOdd);
    SampleSums read;
    read.pixels.assign(3, PixelSums(0));
    REQUIRE(read_half_sums(path, back, read, error));
    std::remove(path.c_str());
    for (size_t p = 0; p < 3; ++p)
        REQUIRE(std::memcmp(&read.pixels[p].half[1], &sums.pixels[p].half[1],
                            sizeof(HalfSums)) == 0);
}
