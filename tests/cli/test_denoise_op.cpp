// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The --denoise pipeline against the plugins run directly: the mask blend,
// beauty = direct + filtered indirect, what is kept, and NaN repair.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include "denoise/deep_redistribute.h"
#include "denoise/denoise_op.h"
#include "test_support.h"

using namespace gk;
using namespace OIIO;

namespace {

struct Fixture {
    PluginRegistry plugins;
    std::unique_ptr<ColorContext> color;
    Fixture()
    {
        std::string error;
        color = ColorContext::load(test::shipped_ocio_config(), error);
        REQUIRE(color);
    }
    DenoiseParams params(const std::string& filter = "gradient") const
    {
        DenoiseParams p;
        p.plugins                 = &plugins;
        p.color                   = color.get();
        p.filter                  = filter;
        p.filter_params["radius"] = "2";
        return p;
    }
};

std::vector<float> channels_of(const ImageBuf& buf, const std::string& layer)
{
    std::vector<int> idx;
    std::string error;
    REQUIRE(find_layer(buf.spec(), layer, {"R", "G", "B"}, "test", idx, error));
    std::vector<float> out(size_t(buf.spec().image_pixels()) * 3);
    for (int k = 0; k < 3; ++k) {
        ROI one     = buf.roi();
        one.chbegin = idx[k];
        one.chend   = idx[k] + 1;
        buf.get_pixels(one, TypeFloat, out.data() + k, 3 * sizeof(float),
                       3 * sizeof(float) * buf.spec().width);
    }
    return out;
}

// The reference: the indirect light through Lab, one plugin run by hand with
// its defaults (plus radius 2) and a normalised gradient, and back.
std::vector<float> plugin_result(const Fixture& f, const ImageBuf& src,
                                 const std::string& filter)
{
    std::string error;
    const FilterPlugin* plugin = f.plugins.find(filter, error);
    REQUIRE(plugin);
    std::vector<double> values;
    REQUIRE(plugin->resolve_params({{"radius", "2"}}, values, error));
    int w = src.spec().width, h = src.spec().height;
    std::vector<float> lab = channels_of(src, "indirect");
    REQUIRE(rgb_to_lab(*f.color, "lin_rec709", "CIE-XYZ-D65", lab.data(), w, h, error));
    std::vector<float> gradient(lab.size());
    std::vector<int> gidx;
    REQUIRE(find_layer(src.spec(), "gradient", {"X", "Y", "Z"}, "g", gidx, error));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float g[3], len = 0;
            for (int c = 0; c < 3; ++c) {
                g[c] = src.getchannel(src.spec().x + x, src.spec().y + y, 0, gidx[c]);
                len += g[c] * g[c];
            }
            for (int c = 0; c < 3; ++c)
                gradient[3 * (size_t(y) * w + x) + c] = g[c] / std::sqrt(len);
        }
    std::vector<float> out(lab.size());
    REQUIRE(plugin->run(w, h, lab.data(), gradient.data(), out.data(), values, 1, error));
    REQUIRE(lab_to_rgb(*f.color, "lin_rec709", "CIE-XYZ-D65", out.data(), w, h, error));
    return out;
}

void check_close(const std::vector<float>& actual, const std::vector<float>& expected)
{
    REQUIRE(actual.size() == expected.size());
    for (size_t i = 0; i < actual.size(); ++i) {
        INFO("value " << i);
        CHECK(actual[i] == Approx(expected[i]).epsilon(1e-5).margin(1e-6));
    }
}

ImageBuf denoised(const Fixture& f, const ImageBuf& src,
                  const std::string& filter = "gradient")
{
    ImageBuf dst;
    bool ok = denoise(dst, src, f.params(filter));
    INFO(dst.geterror());
    REQUIRE(ok);
    return dst;
}

} // namespace

TEST_CASE("mask 1 gives the chosen filter, mask 0 the bilateral, 0.5 their average",
          "[pipeline]")
{
    Fixture f;
    ImageBuf one                 = test::make_render({16, 12, 1.0f});
    ImageBuf zero                = test::make_render({16, 12, 0.0f});
    ImageBuf half                = test::make_render({16, 12, 0.5f});
    std::vector<float> chosen    = plugin_result(f, one, "gradient");
    std::vector<float> bilateral = plugin_result(f, one, "bilateral");
    REQUIRE(chosen != bilateral); // else the blend test could not fail

    check_close(channels_of(denoised(f, one), "indirect_denoised"), chosen);
    check_close(channels_of(denoised(f, zero), "indirect_denoised"), bilateral);
    std::vector<float> average(chosen.size());
    for (size_t i = 0; i < average.size(); ++i)
        average[i] = 0.5f * (chosen[i] + bilateral[i]);
    check_close(channels_of(denoised(f, half), "indirect_denoised"), average);
}

/// Every value of `image`, all channels, in file order.
std::vector<float> all_values(const ImageBuf& image)
{
    std::vector<float> values(size_t(image.spec().image_pixels()) *
                              size_t(image.nchannels()));
    REQUIRE(image.get_pixels(image.roi(), TypeFloat, values.data()));
    return values;
}

TEST_CASE(
    "filtering only where each filter's result is used changes no bit of the output",
    "[pipeline]")
{
    Fixture f;
    const std::string filter =
        GENERATE("gradient", "bilateral", "extbilateral", "trilateral");
    // Mask 0, mask 1, and discs of medium with a soft edge in a 40x32 frame:
    // a small one, so that each filter's bounding box is a part of the
    // frame, and a large one whose middle is further than the window's
    // radius from any pixel with mask < 1, so that the bilateral skips it.
    const float constant = GENERATE(0.0f, 1.0f, -8.0f, -15.0f);
    ImageBuf src         = test::make_render({40, 32, std::max(constant, 0.0f)});
    if (constant < 0) {
        const int mask = src.spec().channelindex("mask.Y");
        REQUIRE(mask >= 0);
        const float cx = constant < -8 ? 20.0f : 24.0f,
                    cy = constant < -8 ? 16.0f : 12.0f;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 40; ++x) {
                const float d = std::hypot(x - cx, y - cy);
                float pixel[64];
                src.getpixel(x, y, pixel, src.nchannels());
                pixel[mask] = std::clamp(-constant - d, 0.0f, 1.0f);
                src.setpixel(x, y, pixel, src.nchannels());
            }
    }
    INFO(filter << ", mask "
                << (constant < 0 ? "disc of radius " + std::to_string(-constant)
                                 : std::to_string(constant)));
    REQUIRE(src.nchannels() <= 64);
    ::setenv("GKDENOISE_WHOLE_FRAME", "1", 1);
    const ImageBuf whole = denoised(f, src, filter);
    ::unsetenv("GKDENOISE_WHOLE_FRAME");
    const ImageBuf restricted  = denoised(f, src, filter);
    const std::vector<float> a = all_values(restricted), b = all_values(whole);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

TEST_CASE("a file denoised in place, read with room for the new layers, is the same file",
          "[pipeline]")
{
    // Read right before --denoise (options between), a float file gets its
    // pixels with room for the denoised layers and is filtered in place;
    // after --ch it is copied as before. Both outputs must be the same.
    const std::string in = test::scratch("in_place.exr");
    REQUIRE(test::gkrender("--scene cloud --res 40x32 --spp 4 -o " + in).status == 0);
    const ImageBuf header(in);
    const std::string all = Strutil::join(header.spec().channelnames, ",");
    for (const std::string filter : {"gradient", "volume"}) {
        INFO(filter);
        const std::string modifiers = " --denoise:filter=" + filter + ":radius=2 -o ";
        const std::string in_place  = test::scratch("in_place_" + filter + ".exr"),
                          copied    = test::scratch("copied_" + filter + ".exr");
        test::RunResult a =
            test::gkdenoise(in + " --threads 2 -v" + modifiers + in_place);
        INFO(a.output);
        REQUIRE(a.status == 0);
        const size_t added = filter == "volume" ? 6 : 3; // direct and indirect, or one
        CHECK_THAT(a.output, Catch::Contains(std::to_string(header.nchannels() + added) +
                                             " channels)"));
        test::RunResult b =
            test::gkdenoise("-q " + in + " --ch " + all + modifiers + copied);
        INFO(b.output);
        REQUIRE(b.status == 0);
        const ImageBuf x(in_place), y(copied);
        REQUIRE(x.spec().channelnames == y.spec().channelnames);
        CHECK(x.spec().channelnames.size() > header.spec().channelnames.size());
        const std::vector<float> xv = all_values(x), yv = all_values(y);
        REQUIRE(xv.size() == yv.size());
        CHECK(std::memcmp(xv.data(), yv.data(), xv.size() * sizeof(float)) == 0);
    }
}

TEST_CASE("beauty is direct plus the filtered indirect and alpha is untouched",
          "[pipeline]")
{
    Fixture f;
    ImageBuf src                = test::make_render({16, 12, -1.0f});
    ImageBuf dst                = denoised(f, src);
    std::vector<float> direct   = channels_of(src, "direct");
    std::vector<float> filtered = channels_of(dst, "indirect_denoised");
    std::vector<float> beauty   = channels_of(dst, "");
    for (size_t i = 0; i < beauty.size(); ++i)
        CHECK(beauty[i] == Approx(direct[i] + filtered[i]).epsilon(1e-6));
    CHECK(channels_of(dst, "indirect") == channels_of(src, "indirect"));
    ImageBuf alpha_in  = ImageBufAlgo::channels(src, 1, {3});
    ImageBuf alpha_out = ImageBufAlgo::channels(dst, 1, {3});
    CHECK(ImageBufAlgo::compare(alpha_in, alpha_out, 0, 0).maxerror == 0);
}

TEST_CASE("the run's times name each plugin it ran, within the filtering", "[pipeline]")
{
    Fixture f;
    const ImageBuf src   = test::make_render({16, 12, -1.0f}); // mask 0..1: both run
    DenoiseParams params = f.params();
    DenoiseTimes times;
    params.times = &times;
    ImageBuf dst;
    REQUIRE(denoise(dst, src, params));
    REQUIRE(times.plugin_runs.size() == 2);
    CHECK(times.plugin_runs[0].first == "gradient");
    CHECK(times.plugin_runs[1].first == "bilateral");
    const double runs = times.plugin_runs[0].second + times.plugin_runs[1].second;
    CHECK(runs > 0);
    CHECK(times.filters >= runs);
    CHECK(times.layers > 0);
    CHECK(times.lab > 0); // the gradient filter works in Lab
    CHECK(times.assembly > 0);
}

TEST_CASE("every input channel, both windows and the metadata are kept", "[pipeline]")
{
    Fixture f;
    ImageBuf src        = test::make_render({16, 12, 1.0f, /*overscan=*/3});
    ImageBuf dst        = denoised(f, src, "bilateral");
    const ImageSpec &in = src.spec(), &out = dst.spec();
    CHECK(out.x == in.x);
    CHECK(out.y == in.y);
    CHECK(out.width == in.width);
    CHECK(out.full_width == in.full_width);
    CHECK(out.full_height == in.full_height);
    REQUIRE(out.nchannels == in.nchannels + 3);
    for (int c = 0; c < in.nchannels; ++c)
        CHECK(out.channelnames[c] == in.channelnames[c]);
    CHECK(out.channelnames[in.nchannels] == "indirect_denoised.R");
    CHECK(out.get_int_attribute("gkrender:spp") == 16);
    CHECK(out.get_string_attribute("oiio:ColorSpace") == "lin_rec709");
    CHECK(out.get_string_attribute("gkdenoise:filter") == "bilateral");
    CHECK_THAT(out.get_string_attribute("gkdenoise:params"), Catch::Contains("radius=2"));
    // Data layers come through bit for bit.
    for (const char* name : {"mask.Y", "gradient.X", "depth.Z", "variance.B"}) {
        int c      = in.channelindex(name);
        ImageBuf a = ImageBufAlgo::channels(src, 1, {c});
        ImageBuf b = ImageBufAlgo::channels(dst, 1, {c});
        INFO(name);
        CHECK(ImageBufAlgo::compare(a, b, 0, 0).maxerror == 0);
    }
}

TEST_CASE("NaN and Inf in the indirect light are reported and do not spread",
          "[pipeline]")
{
    Fixture f;
    ImageBuf src = test::make_render({16, 12, 1.0f});
    int r        = src.spec().channelindex("indirect.R");
    float nan = std::nanf(""), inf = INFINITY;
    std::vector<float> px(src.nchannels());
    src.getpixel(5, 4, px.data());
    px[r] = nan;
    src.setpixel(5, 4, px.data());
    src.getpixel(10, 7, px.data());
    px[r + 1] = inf;
    src.setpixel(10, 7, px.data());

    std::vector<std::string> warnings;
    DenoiseParams params = f.params();
    params.warn          = [&](const std::string& w) { warnings.push_back(w); };
    ImageBuf dst;
    REQUIRE(denoise(dst, src, params));
    REQUIRE(warnings.size() == 1);
    CHECK_THAT(warnings[0],
               Catch::Contains("2 non-finite") && Catch::Contains("x=5, y=4"));
    for (float v : channels_of(dst, "indirect_denoised"))
        REQUIRE(std::isfinite(v));
}

TEST_CASE("a non-finite pixel is replaced by the mean of its finite neighbours",
          "[pipeline]")
{
    // 3x3, centre NaN, one neighbour Inf: the centre gets the mean of the
    // other seven; the Inf gets the mean of its finite neighbours, which do
    // not include the (original) NaN centre.
    std::vector<float> rgb(27);
    for (int i = 0; i < 9; ++i)
        for (int c = 0; c < 3; ++c)
            rgb[3 * i + c] = float(i);
    rgb[3 * 4]             = std::nanf("");
    rgb[3 * 1 + 2]         = INFINITY;
    NonFiniteReport report = repair_nonfinite(rgb.data(), 3, 3, 10, 20);
    CHECK(report.count == 2);
    CHECK(report.first_x == 11);
    CHECK(report.first_y == 20);
    CHECK(rgb[3 * 4] == Approx((0 + 2 + 3 + 5 + 6 + 7 + 8) / 7.0));
    CHECK(rgb[3 * 1 + 2] == Approx((0 + 2 + 3 + 5) / 4.0));
    CHECK(rgb[0] == 0.0f); // finite pixels untouched
}

TEST_CASE("a deep input comes back deep, and flattens to the flat result", "[pipeline]")
{
    Fixture f;
    const ImageBuf deep = test::make_deep_render(test::make_render({8, 8, 1.0f}));
    const ImageBuf flat = ImageBufAlgo::flatten(deep); // what oiiotool --flatten does
    ImageBuf dst;
    const bool ok = denoise(dst, deep, f.params("bilateral"));
    INFO(dst.geterror());
    REQUIRE(ok);
    REQUIRE(dst.deep());
    CHECK(dst.spec().get_string_attribute("gkdenoise:filter") == "bilateral");
    const ImageBuf expected       = denoised(f, flat, "bilateral");
    const ImageBuf dst_flat       = ImageBufAlgo::flatten(dst);
    const std::vector<float> got  = channels_of(dst_flat, ""),
                             want = channels_of(expected, "");
    const DeepData &in = *deep.deepdata(), &out = *dst.deepdata();
    const int z = deep.spec().z_channel, a = deep.spec().channelindex("A");
    for (int64_t p = 0; p < int64_t(deep.spec().image_pixels()); ++p) {
        REQUIRE(out.samples(p) == in.samples(p)); // an empty pixel stays empty
        for (int s = 0; s < in.samples(p); ++s) {
            CHECK(out.deep_value(p, z, s) == in.deep_value(p, z, s));
            CHECK(out.deep_value(p, a, s) == in.deep_value(p, a, s));
        }
        if (in.samples(p) == 0) continue;
        for (int c = 0; c < 3; ++c)
            CHECK(got[3 * p + c] == Approx(want[3 * p + c]).margin(1e-3));
    }
    // The light layers are kept as they were, in every sample.
    const int r = deep.spec().channelindex("indirect.R");
    CHECK(out.deep_value(9, r, 1) == in.deep_value(9, r, 1));
}

TEST_CASE("deep samples keep their share of the pixel; an unlit pixel gets the front",
          "[pipeline]")
{
    ImageSpec spec(2, 1, 0, TypeFloat);
    spec.channelnames = {"R", "A", "Z"};
    spec.nchannels    = 3;
    spec.deep         = true;
    ImageBuf deep(spec);
    for (int x = 0; x < 2; ++x) {
        deep.set_deep_samples(x, 0, 0, 2);
        deep.set_deep_value(x, 0, 0, 0, 0, x == 0 ? 0.2f : 0.0f);
        deep.set_deep_value(x, 0, 0, 0, 1, x == 0 ? 0.6f : 0.0f);
        deep.set_deep_value(x, 0, 0, 1, 0, 0.5f);
        deep.set_deep_value(x, 0, 0, 1, 1, 1.0f);
    }
    ImageBuf flattened = ImageBufAlgo::flatten(deep);
    ImageBuf target;
    REQUIRE(target.copy(flattened));
    target.setpixel(0, 0, std::vector<float>{1.0f, 1.0f, 0.0f}.data());
    target.setpixel(1, 0, std::vector<float>{0.25f, 1.0f, 0.0f}.data());
    std::string error;
    REQUIRE(redistribute_to_deep(deep, flattened, target, {"R"}, error));
    // Pixel 0 flattens to 0.2 + 0.5 * 0.6 = 0.5; scaled by 2, each sample doubles.
    CHECK(deep.deep_value(0, 0, 0, 0, 0) == Approx(0.4f));
    CHECK(deep.deep_value(0, 0, 0, 0, 1) == Approx(1.2f));
    // Pixel 1 had no light to scale: the front sample takes it all.
    CHECK(deep.deep_value(1, 0, 0, 0, 0) == Approx(0.25f));
    CHECK(deep.deep_value(1, 0, 0, 0, 1) == 0.0f);
    ImageBuf check = ImageBufAlgo::flatten(deep);
    CHECK(check.getchannel(0, 0, 0, 0) == Approx(1.0f));
    CHECK(check.getchannel(1, 0, 0, 0) == Approx(0.25f));
}

TEST_CASE("layer modifiers read layers of other names", "[pipeline]")
{
    Fixture f;
    ImageBuf src = test::make_render({16, 12, 1.0f});
    for (std::string& name : src.specmod().channelnames)
        if (Strutil::starts_with(name, "indirect."))
            name = "gi." + name.substr(9);
        else if (name == "mask.Y")
            name = "coverage.Y";
    DenoiseParams params = f.params("bilateral");
    ImageBuf dst;
    CHECK_FALSE(denoise(dst, src, params));
    CHECK_THAT(dst.geterror(), Catch::Contains("no layer 'indirect'") &&
                                   Catch::Contains("gi, coverage") &&
                                   Catch::Contains("--denoise:indirect=NAME"));
    params.layers.indirect = "gi";
    params.layers.mask     = "coverage";
    ImageBuf renamed;
    REQUIRE(denoise(renamed, src, params));
    CHECK(renamed.spec().channelindex("gi_denoised.B") >= 0);
}
