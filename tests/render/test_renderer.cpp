// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Properties of the whole render: determinism, AOV consistency, deep output.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "render/aov_output.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

SceneDesc small_cloud(int size, int spp)
{
    SceneDesc d        = builtin_scene("cloud");
    d.medium.grid_data = make_builtin_grid("cloud", 40);
    d.camera.width = d.camera.height = size;
    d.render.spp                     = spp;
    return d;
}

} // namespace

TEST_CASE("the same seed gives a bit-identical image for 1 and 2 threads")
{
    Scene scene = make_scene(small_cloud(24, 4));
    Film one    = render(scene, RenderOptions{1, false});
    Film two    = render(scene, RenderOptions{2, false});
    for (const AovLayer& layer : aov_layers()) {
        INFO("layer " << layer.name);
        REQUIRE(same_bits(one.plane(layer.id), two.plane(layer.id)));
    }
}

TEST_CASE("a different seed gives a different image")
{
    SceneDesc d   = small_cloud(16, 2);
    Film a        = render(make_scene(d), RenderOptions{0, false});
    d.render.seed = 2;
    Film b        = render(make_scene(d), RenderOptions{0, false});
    REQUIRE(!same_bits(a.plane(Aov::beauty), b.plane(Aov::beauty)));
}

TEST_CASE("beauty equals direct plus indirect in every pixel")
{
    Film film = render(make_scene(small_cloud(20, 8)), RenderOptions{0, false});
    double indirect_total = 0;
    for (size_t p = 0; p < film.pixels(); ++p)
        for (int c = 0; c < 3; ++c) {
            float sum = film.value(Aov::direct, p, c) + film.value(Aov::indirect, p, c);
            REQUIRE(film.value(Aov::beauty, p, c) ==
                    Approx(sum).epsilon(1e-5).margin(1e-6));
            indirect_total += film.value(Aov::indirect, p, c);
        }
    REQUIRE(indirect_total > 0); // multiple scattering is present at all
}

TEST_CASE(
    "max_depth 1 renders the same single scattering as the direct layer of a full render")
{
    // Both estimate light after exactly one scattering event; at the depth
    // limit the environment sample must not keep only its MIS share (the
    // Mitsuba cross-check found that bug: 1.8% too dark at max_depth 1).
    SceneDesc d        = small_cloud(24, 64);
    Film full          = render(make_scene(d), RenderOptions{0, false});
    d.render.max_depth = 1;
    d.render.seed      = 2;
    Film single        = render(make_scene(d), RenderOptions{0, false});
    for (int c = 0; c < 3; ++c) {
        double single_mean = 0, direct_mean = 0, variance_sum = 0;
        for (size_t p = 0; p < full.pixels(); ++p) {
            single_mean += single.value(Aov::beauty, p, c);
            direct_mean += full.value(Aov::direct, p, c);
            variance_sum += single.value(Aov::variance, p, c) +
                            full.value(Aov::direct_variance, p, c);
        }
        double n  = double(full.pixels());
        double se = std::sqrt(variance_sum) / n;
        REQUIRE(single_mean / n == Approx(direct_mean / n).margin(4 * se));
    }
}

TEST_CASE("the two half buffers of each layer average to the layer")
{
    Film film = render(make_scene(small_cloud(16, 7)), RenderOptions{0, false});
    const Aov layers[][3] = {{Aov::beauty, Aov::beauty_a, Aov::beauty_b},
                             {Aov::direct, Aov::direct_a, Aov::direct_b},
                             {Aov::indirect, Aov::indirect_a, Aov::indirect_b}};
    for (const auto& [whole, a, b] : layers) {
        INFO("layer " << aov_name(whole));
        bool halves_differ = false;
        for (size_t p = 0; p < film.pixels(); ++p)
            for (int c = 0; c < 3; ++c) {
                // 7 samples: 4 even ones in half a, 3 odd ones in half b.
                float mean = (4 * film.value(a, p, c) + 3 * film.value(b, p, c)) / 7;
                REQUIRE(mean ==
                        Approx(film.value(whole, p, c)).epsilon(1e-5).margin(1e-6));
                halves_differ |= film.value(a, p, c) != film.value(b, p, c);
            }
        REQUIRE(halves_differ);
    }
}

TEST_CASE("mask, gradient and depth are set exactly where camera rays meet the medium")
{
    Film film = render(make_scene(small_cloud(24, 4)), RenderOptions{0, false});
    int hits  = 0;
    for (size_t p = 0; p < film.pixels(); ++p) {
        float len = film.rgb(Aov::gradient, p).length();
        if (film.value(Aov::mask, p) == 0) {
            REQUIRE(len == 0);
            REQUIRE(film.value(Aov::depth, p) == 0);
        } else {
            ++hits;
            REQUIRE(len == Approx(1.0f).epsilon(1e-4));
            REQUIRE(film.value(Aov::depth, p) > 2.0f); // camera is 3.2 from the centre
        }
    }
    REQUIRE(hits > 0);
    REQUIRE(hits < int(film.pixels()));
}

TEST_CASE("a transparent background gives alpha equal to the medium's opacity")
{
    SceneDesc d          = small_cloud(16, 16);
    d.render.transparent = true;
    Film film            = render(make_scene(d), RenderOptions{0, false});
    REQUIRE(film.value(Aov::beauty, 0, 3) == 0); // the corner sees only sky
    float max_alpha = 0;
    for (size_t p = 0; p < film.pixels(); ++p)
        max_alpha = std::max(max_alpha, film.value(Aov::beauty, p, 3));
    REQUIRE(max_alpha > 0.9f);
}

TEST_CASE("flattening the deep output reproduces the flat beauty")
{
    Scene scene = make_scene(small_cloud(20, 16));
    RenderOptions options{0, false, true, 8};
    Film film        = render(scene, options);
    std::string path = "test_deep_flatten.exr", error;
    OutputMetadata meta;
    meta.scene = "cloud";
    meta.spp   = 16;
    REQUIRE(write_deep_exr(film, path, meta, error));
    OIIO::ImageBuf deep(path);
    REQUIRE(deep.read(0, 0, true));
    REQUIRE(deep.deep());
    // IBA::flatten is what `oiiotool --flatten` runs.
    OIIO::ImageBuf flat = OIIO::ImageBufAlgo::flatten(deep);
    REQUIRE(!flat.has_error());
    int r = flat.spec().channelindex("R"), a = flat.spec().channelindex("A");
    for (int y = 0; y < film.height; ++y)
        for (int x = 0; x < film.width; ++x) {
            size_t p = film.index(x, y);
            for (int c = 0; c < 3; ++c) {
                float expected = film.value(Aov::beauty, p, c);
                REQUIRE(flat.getchannel(x, y, 0, r + c) ==
                        Approx(expected).epsilon(1e-3).margin(1e-6));
            }
            REQUIRE(flat.getchannel(x, y, 0, a) ==
                    Approx(film.value(Aov::beauty, p, 3)).epsilon(1e-3));
        }
    std::remove(path.c_str());
}

TEST_CASE("deep samples are sorted and do not overlap")
{
    Film film = render(make_scene(small_cloud(12, 16)), RenderOptions{0, false, true, 8});
    size_t total = 0;
    for (const auto& pixel : film.deep) {
        for (size_t s = 0; s < pixel.size(); ++s) {
            REQUIRE(pixel[s].z <= pixel[s].z_back);
            if (s > 0) REQUIRE(pixel[s - 1].z_back <= pixel[s].z);
            REQUIRE(pixel[s].alpha > 0);
            REQUIRE(pixel[s].alpha <= 1);
        }
        total += pixel.size();
    }
    REQUIRE(total > film.deep.size()); // more than the background sample alone
}

TEST_CASE("a stopped render holds exactly the samples it reports, in every layer")
{
    // Stopped from another thread, as gkrender's SIGINT handler does, after
    // some passes of a render that could not finish: the film must be the
    // render of the count it reports, bit for bit, its deep samples too.
    SceneDesc d       = small_cloud(8, 1 << 20);
    const Scene scene = make_scene(d);
    std::atomic<bool> stop{false};
    RenderOptions options{0, false};
    options.deep = true;
    options.stop = &stop;
    std::thread stopper([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        stop = true;
    });
    const Film stopped = render(scene, options);
    stopper.join();
    const int spp = stopped.samples_per_pixel;
    REQUIRE(spp >= 1);
    REQUIRE(spp < d.render.spp);

    d.render.spp     = spp;
    options.stop     = nullptr;
    const Film whole = render(make_scene(d), options);
    REQUIRE(whole.samples_per_pixel == spp);
    for (const AovLayer& layer : aov_layers()) {
        INFO("layer " << layer.name);
        REQUIRE(same_bits(stopped.plane(layer.id), whole.plane(layer.id)));
    }
    for (size_t p = 0; p < whole.pixels(); ++p) {
        REQUIRE(stopped.deep[p].size() == whole.deep[p].size());
        for (size_t k = 0; k < whole.deep[p].size(); ++k)
            REQUIRE(std::memcmp(&stopped.deep[p][k], &whole.deep[p][k],
                                sizeof(DeepSample)) == 0);
    }
}
