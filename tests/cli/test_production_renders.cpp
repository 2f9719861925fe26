// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// --denoise on renders from production renderers: Cycles-, Arnold- and
// Karma-style files with their layer names, no direct layer and no guides.
// What must hold: the light the volume layers do not carry (the sky) is kept,
// the preset is found from the header, and each suspicious layer is reported.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include "denoise/layer_lookup.h"
#include "denoise/renderer_presets.h"
#include "test_support.h"

using namespace gk;
using namespace OIIO;

namespace {

// The layers a volume render from a production renderer holds, by role.
struct ForeignNames {
    std::string color, direct, indirect, alpha_channel;
};

const ForeignNames kCycles = {"ViewLayer.Combined", "ViewLayer.VolumeDir",
                              "ViewLayer.VolumeInd", "ViewLayer.Combined.A"};
const ForeignNames kKarma  = {"", "directvolume", "indirectvolume", "A"};

const float kSky[3] = {0.3f, 0.5f, 0.9f};

/// A cloud in front of a sky: coverage (alpha) ramps from 0 to 1 left to
/// right; colour = sky * (1 - alpha) + volume direct + noisy volume indirect,
/// so the volume layers alone do not add up to the colour. Also a constant
/// Mist and a Depth beyond 1, as Cycles writes them.
ImageBuf foreign_render(const ForeignNames& names, int width = 24, int height = 16,
                        unsigned seed = 7)
{
    ImageSpec spec(width, height, 0, TypeFloat);
    for (const char* c : {"R", "G", "B", "A"})
        spec.channelnames.push_back(layer_channel(names.color, c));
    for (const std::string& layer : {names.direct, names.indirect})
        for (const char* c : {"R", "G", "B"})
            spec.channelnames.push_back(layer + "." + c);
    spec.channelnames.push_back("ViewLayer.Mist.Z");
    spec.channelnames.push_back("ViewLayer.Depth.Z");
    spec.nchannels = int(spec.channelnames.size());
    spec.attribute("oiio:ColorSpace", "lin_rec709");
    ImageBuf buf(spec);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(0.5f, 1.5f);
    for (ImageBuf::Iterator<float> it(buf); !it.done(); ++it) {
        const float alpha = float(it.x()) / float(width - 1);
        for (int c = 0; c < 3; ++c) {
            const float direct   = alpha * (0.4f - 0.05f * c);
            const float indirect = alpha * (0.3f + 0.1f * c) * noise(rng);
            it[c]                = kSky[c] * (1 - alpha) + direct + indirect;
            it[4 + c]            = direct;
            it[7 + c]            = indirect;
        }
        it[3]  = alpha;
        it[10] = 0.37f;
        it[11] = 5.0f + alpha;
    }
    return buf;
}

ImageBuf cycles_render(unsigned seed = 7)
{
    ImageBuf buf = foreign_render(kCycles, 24, 16, seed);
    buf.specmod().attribute("BlenderMultiChannel", "Blender V2.55.1 and newer");
    return buf;
}

std::string write_scratch(const ImageBuf& image, const std::string& name)
{
    const std::string path = test::scratch(name);
    test::write_image(image, path);
    return path;
}

std::vector<float> layer_pixels(const ImageBuf& buf, const std::string& layer)
{
    std::vector<int> channels;
    std::string error;
    REQUIRE(find_layer(buf.spec(), layer, {"R", "G", "B"}, "test", channels, error));
    return read_channels(buf, buf.roi(), channels);
}

ImageBuf read_back(const std::string& path)
{
    ImageBuf buf(path);
    REQUIRE(buf.read(0, 0, true, TypeFloat));
    return buf;
}

// Mean squared difference of horizontal neighbours: the noise, mostly, as
// the signal is a smooth ramp.
double roughness(const std::vector<float>& v, int width)
{
    double sum   = 0;
    size_t count = 0;
    for (size_t i = 0; i + 3 < v.size(); ++i)
        if ((i / 3 + 1) % size_t(width) != 0) {
            const double d = v[i + 3] - v[i];
            sum += d * d;
            ++count;
        }
    return sum / double(count);
}

/// The remainder's layer beside the colour: "ViewLayer.Combined" ->
/// "ViewLayer.remainder".
std::string remainder_layer(const ForeignNames& n)
{
    const size_t dot = n.color.rfind('.');
    return dot == std::string::npos ? "remainder"
                                    : n.color.substr(0, dot + 1) + "remainder";
}

// The output colour is the input colour with the indirect light, the direct
// light and the remainder (colour - direct - indirect: the sky) where the
// filter filters them too (the volume filter: it writes a "_denoised" layer
// for each then), replaced by their filtered versions. Where there is no
// medium it is the sky, plus only what the filter spread from the cloud's
// edge: not black.
void check_colour_rebuilt(const ImageBuf& in, const ImageBuf& out, const ForeignNames& n)
{
    const std::vector<float> color_in    = layer_pixels(in, n.color),
                             color_out   = layer_pixels(out, n.color);
    std::vector<float> expected          = color_in;
    const std::vector<float> direct_in   = layer_pixels(in, n.direct),
                             indirect_in = layer_pixels(in, n.indirect);
    for (const std::string& light : {n.indirect, n.direct, remainder_layer(n)}) {
        std::vector<int> channels;
        std::string error;
        const bool filtered = find_layer(out.spec(), light + "_denoised", {"R", "G", "B"},
                                         "test", channels, error);
        if (light == n.indirect) REQUIRE(filtered);
        if (!filtered) continue;
        std::vector<float> before = color_in;
        if (light == remainder_layer(n))
            for (size_t i = 0; i < before.size(); ++i)
                before[i] -= direct_in[i] + indirect_in[i];
        else
            before = layer_pixels(in, light);
        const std::vector<float> after = layer_pixels(out, light + "_denoised");
        for (size_t i = 0; i < expected.size(); ++i)
            expected[i] += after[i] - before[i];
    }
    for (size_t i = 0; i < color_out.size(); ++i)
        REQUIRE(color_out[i] == Approx(expected[i]).margin(1e-5));
    const int width = in.spec().width;
    for (int y = 0; y < in.spec().height; ++y)
        for (int c = 0; c < 3; ++c) { // x = 0: alpha 0, all sky
            const float v = color_out[3 * size_t(y * width) + c];
            CHECK(v >= 0.999f * kSky[c]);
            CHECK(v <= kSky[c] + 0.05f);
        }
    CHECK(roughness(layer_pixels(out, n.indirect + "_denoised"), width) <
          0.5 * roughness(layer_pixels(in, n.indirect), width)); // it did filter
}

void check_refused(const std::string& arguments, const std::string& output,
                   const std::string& message)
{
    test::RunResult r = test::gkdenoise(arguments);
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("gkdenoise: error") && Catch::Contains(message));
    CHECK_FALSE(test::file_exists(output));
}

} // namespace

TEST_CASE("a Cycles render is read with the preset its header names, and its sky kept",
          "[production]")
{
    const ImageBuf in     = cycles_render();
    const std::string src = write_scratch(in, "cycles.exr");
    const std::string out = test::scratch("cycles_dn.exr");
    test::RunResult r = test::gkdenoise("-v " + src + " --denoise:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("Blender Cycles render") &&
                             Catch::Contains("BlenderMultiChannel") &&
                             Catch::Contains("filter=bilateral"));
    const ImageBuf result = read_back(out);
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "bilateral");
    CHECK(result.spec().get_string_attribute("BlenderMultiChannel") ==
          "Blender V2.55.1 and newer");
    check_colour_rebuilt(in, result, kCycles);
}

TEST_CASE("a direct layer without the sky is reported where the renderer's holds it, and "
          "the sky is kept",
          "[production]")
{
    // The case that once gave a black sky with exit 0: the beauty was
    // rebuilt as direct + filtered indirect.
    const ImageBuf in     = cycles_render();
    const std::string src = write_scratch(in, "cycles_direct.exr");
    const std::string out = test::scratch("cycles_direct_dn.exr");
    // Cycles' volume passes leave the sky out by design: nothing to report.
    test::RunResult cycles =
        test::gkdenoise(src + " --denoise:radius=2:direct=ViewLayer.VolumeDir -o " + out);
    INFO(cycles.output);
    REQUIRE(cycles.status == 0);
    CHECK_THAT(cycles.output, !Catch::Contains("is not direct + indirect"));
    check_colour_rebuilt(in, read_back(out), kCycles);
    // gkrender's direct layer holds it: the same layers read as gkrender's are
    // reported.
    test::RunResult gkrender = test::gkdenoise(
        src +
        " --denoise:radius=2:preset=gkrender:color=ViewLayer.Combined:direct=ViewLayer."
        "VolumeDir:indirect=ViewLayer.VolumeInd:mask=ViewLayer.Combined.A -o " +
        out);
    INFO(gkrender.output);
    REQUIRE(gkrender.status == 0);
    CHECK_THAT(gkrender.output, Catch::Contains("the colour is not direct + indirect") &&
                                    Catch::Contains("ViewLayer.VolumeDir") &&
                                    Catch::Contains("x=0"));
    check_colour_rebuilt(in, read_back(out), kCycles);
}

TEST_CASE("a light layer brighter than the colour is reported as not a part of it",
          "[production]")
{
    const std::string src = write_scratch(cycles_render(), "cycles_swapped.exr");
    const std::string out = test::scratch("cycles_swapped_dn.exr");
    test::RunResult r     = test::gkdenoise(
            src +
            " --denoise:radius=2:color=ViewLayer.VolumeInd:indirect=ViewLayer.Combined -o " +
            out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output,
               Catch::Contains("'ViewLayer.Combined' (indirect=) is brighter than "
                               "the colour") &&
                   Catch::Contains("not a part of the colour"));
}

TEST_CASE("a mask that is constant or outside [0, 1], and a colour layer as gradient, "
          "are reported",
          "[production]")
{
    ImageBuf in = cycles_render();
    // Guides joined from gkrender would bring a gradient; borrow any layer.
    ImageBuf with_gradient;
    ImageBuf gradient = ImageBufAlgo::channels(
        in, 3, {7, 8, 9}, {}, {"gradient.X", "gradient.Y", "gradient.Z"});
    REQUIRE(ImageBufAlgo::channel_append(with_gradient, in, gradient));
    const std::string src = write_scratch(with_gradient, "cycles_guides.exr");
    const std::string out = test::scratch("cycles_guides_dn.exr");
    const std::string run = src + " --denoise:filter=gradient:radius=2:";
    test::RunResult mist  = test::gkdenoise(run + "mask=ViewLayer.Mist.Z -o " + out);
    INFO(mist.output);
    CHECK(mist.status == 0);
    CHECK_THAT(mist.output, Catch::Contains("mask 'ViewLayer.Mist.Z' is 0.37 over the "
                                            "whole image"));
    test::RunResult depth = test::gkdenoise(run + "mask=ViewLayer.Depth.Z -o " + out);
    INFO(depth.output);
    CHECK_THAT(depth.output,
               Catch::Contains("outside [0, 1]") && Catch::Contains("clamped"));
    test::RunResult colour = test::gkdenoise(
        run + "mask=ViewLayer.Combined.A:gradient=ViewLayer.VolumeInd -o " + out);
    INFO(colour.output);
    CHECK(colour.status == 0);
    CHECK_THAT(colour.output, Catch::Contains("has colour channels R, G, B"));
    // The alpha of a transparent render is a mask that varies: no warning.
    CHECK_THAT(colour.output, !Catch::Contains("mask 'ViewLayer.Combined.A'"));
}

TEST_CASE("a Karma render needs preset=karma, and the error says so", "[production]")
{
    const ImageBuf in     = foreign_render(kKarma);
    const std::string src = write_scratch(in, "karma.exr");
    const std::string out = test::scratch("karma_dn.exr");
    check_refused(src + " --denoise:radius=2 -o " + out, out,
                  "the layers look like a Karma render: pass --denoise:preset=karma");
    test::RunResult r =
        test::gkdenoise(src + " --denoise:radius=2:preset=karma -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    check_colour_rebuilt(in, read_back(out), kKarma);
}

TEST_CASE("an unknown preset, or a preset's missing pass, is an error with the fix",
          "[production]")
{
    const std::string src = write_scratch(foreign_render(kKarma), "karma_as_cycles.exr");
    const std::string out = test::scratch("karma_as_cycles_dn.exr");
    check_refused(src + " --denoise:preset=blender -o " + out, out,
                  "unknown preset 'blender' (presets: gkrender, cycles, arnold, karma)");
    check_refused(src + " --denoise:preset=cycles -o " + out, out,
                  "Passes > Light > Volume");
}

TEST_CASE("the Cycles preset finds the view layer and Blender 5's pass names",
          "[production]")
{
    ImageSpec spec(4, 4, 0, TypeFloat);
    spec.channelnames = {"RenderLayer.Combined.R",        "RenderLayer.Combined.G",
                         "RenderLayer.Combined.B",        "RenderLayer.Combined.A",
                         "RenderLayer.Volume Indirect.R", "RenderLayer.Volume Indirect.G",
                         "RenderLayer.Volume Indirect.B"};
    spec.nchannels    = int(spec.channelnames.size());
    spec.attribute("Software", "Blender 5.1.2");
    std::string evidence;
    const RendererPreset* preset = detect_renderer(spec, evidence);
    REQUIRE(preset);
    CHECK(std::string(preset->name) == "cycles");
    CHECK(evidence == "Software");
    const PresetLayers layers = preset_layers(*preset, spec);
    CHECK(layers.color == "RenderLayer.Combined");
    CHECK(layers.indirect == "RenderLayer.Volume Indirect");
    CHECK(layers.direct == "RenderLayer.VolumeDir"); // absent: the 4.x default
    CHECK(layers.mask == "RenderLayer.Combined.A");
}

TEST_CASE("guides rendered by gkrender for a Cycles render join it and run the volume "
          "filter on the one render",
          "[production]")
{
    const ImageBuf in        = cycles_render();
    const std::string src    = write_scratch(in, "cycles_for_guides.exr");
    const std::string guides = test::scratch("cycles_guides_only.exr"),
                      joined = test::scratch("cycles_joined.exr"),
                      out    = test::scratch("cycles_joined_dn.exr");
    test::RunResult g        = test::gkrender(
               "--res 24x16 --spp 4 --guides-only --layer-prefix ViewLayer -o " + guides);
    INFO(g.output);
    REQUIRE(g.status == 0);
    ImageBuf guide_image(guides);
    REQUIRE(guide_image.init_spec(guides, 0, 0));
    CHECK(guide_image.spec().channelindex("ViewLayer.gradient.X") >= 0);
    CHECK(guide_image.spec().channelindex("R") < 0); // no light was traced
    check_refused(src + " --denoise:filter=gradient:radius=2 -o " + out, out,
                  "no layer 'gradient'");
    test::RunResult r = test::gkdenoise(src + " " + guides + " --chappend -o " + joined +
                                        " --denoise:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    // No half buffers, but the guides: the default filter runs on the one
    // render, and denoises the remainder (the sky) too.
    CHECK_THAT(r.output, !Catch::Contains("instead of the default"));
    const ImageBuf result = read_back(out);
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "volume");
    CHECK(result.spec().channelindex("ViewLayer.remainder_denoised.R") >= 0);
    check_colour_rebuilt(in, result, kCycles);
    // The paper's filter finds its mask and gradient under the view layer.
    const std::string by_gradient = test::scratch("cycles_joined_gradient.exr");
    test::RunResult gradient =
        test::gkdenoise(joined + " --denoise:filter=gradient:radius=2 -o " + by_gradient);
    INFO(gradient.output);
    REQUIRE(gradient.status == 0);
    check_colour_rebuilt(in, read_back(by_gradient), kCycles);
}

TEST_CASE("two renders with different seeds become half buffers with an unbiased "
          "variance",
          "[production]")
{
    const ImageBuf a = cycles_render(1), b = cycles_render(2);
    const std::string pa     = write_scratch(a, "cycles_seed1.exr"),
                      pb     = write_scratch(b, "cycles_seed2.exr"),
                      merged = test::scratch("cycles_halves.exr");
    test::RunResult r        = test::gkdenoise(pa + " " + pb + " --halves -o " + merged);
    INFO(r.output);
    REQUIRE(r.status == 0);
    const ImageBuf m = read_back(merged);
    CHECK(m.spec().get_string_attribute("BlenderMultiChannel") != "");
    const std::vector<float> ia       = layer_pixels(a, kCycles.indirect),
                             ib       = layer_pixels(b, kCycles.indirect),
                             mean     = layer_pixels(m, kCycles.indirect),
                             half_a   = layer_pixels(m, "indirect_a"),
                             variance = layer_pixels(m, "indirect_variance");
    double expected = 0, estimated = 0;
    for (size_t i = 0; i < ia.size(); ++i) {
        REQUIRE(mean[i] == Approx(0.5f * (ia[i] + ib[i])));
        REQUIRE(half_a[i] == ia[i]);
        // Each render's noise is base * U(0.5, 1.5), of variance base^2 / 12;
        // the mean of two has half that.
        const int c       = int(i % 3);
        const float alpha = float((i / 3) % 24) / 23.0f;
        const float base  = alpha * (0.3f + 0.1f * c);
        expected += base * base / 24.0;
        estimated += variance[i];
    }
    CHECK(estimated == Approx(expected).epsilon(0.15));
    check_refused(pa + " " + pa + " --halves -o " + merged + "_same.exr",
                  merged + "_same.exr", "are the same render");
}

TEST_CASE("two Cycles renders as halves, with gkrender's guides, run the volume filter",
          "[production]")
{
    const std::string pa     = write_scratch(cycles_render(1), "cycles_v1.exr"),
                      pb     = write_scratch(cycles_render(2), "cycles_v2.exr"),
                      guides = test::scratch("cycles_v_guides.exr"),
                      out    = test::scratch("cycles_v_dn.exr"),
                      mean   = test::scratch("cycles_v_mean.exr");
    REQUIRE(test::gkrender("--res 24x16 --spp 4 --guides-only --layer-prefix ViewLayer "
                           "-o " +
                           guides)
                .status == 0);
    REQUIRE(test::gkdenoise(pa + " " + pb + " --halves -o " + mean).status == 0);
    test::RunResult r = test::gkdenoise(pa + " " + pb + " --halves " + guides +
                                        " --chappend --denoise -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    const ImageBuf result = read_back(out);
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "volume");
    check_colour_rebuilt(read_back(mean), result, kCycles);
}

TEST_CASE("guide_transmitted= names the remainder's guide under another name",
          "[production]")
{
    const std::string src    = write_scratch(cycles_render(), "cycles_seen.exr");
    const std::string guides = test::scratch("cycles_seen_guides.exr");
    REQUIRE(test::gkrender(
                "--res 24x16 --spp 4 --guides-only --layer-prefix ViewLayer -o " + guides)
                .status == 0);
    ImageBuf renamed = read_back(guides);
    for (std::string& name : renamed.specmod().channelnames)
        if (Strutil::starts_with(name, "ViewLayer.guide_transmitted."))
            name = "ViewLayer.seen." + name.substr(name.rfind('.') + 1);
    const std::string renamed_guides = write_scratch(renamed, "cycles_seen_renamed.exr");
    auto remainder = [&](const std::string& guide_file, const std::string& modifier,
                         const std::string& name) {
        const std::string out = test::scratch("cycles_seen_" + name + "_dn.exr");
        test::RunResult r =
            test::gkdenoise(src + " " + guide_file + " --chappend --denoise:radius=2" +
                            modifier + " -o " + out);
        INFO(r.output);
        REQUIRE(r.status == 0);
        return layer_pixels(read_back(out), "ViewLayer.remainder_denoised");
    };
    const std::vector<float> as_written = remainder(guides, "", "written");
    // Renamed and named: the same guide, the same result.
    CHECK(remainder(renamed_guides, ":guide_transmitted=ViewLayer.seen", "named") ==
          as_written);
    // Renamed and not named: the remainder is filtered without its guide.
    CHECK(remainder(renamed_guides, "", "unnamed") != as_written);
}

namespace {

/// An Arnold frame: Arnold's names (bare R,G,B,A beauty, volume_direct,
/// volume_indirect, and the variance AOVs the preset reads, of value
/// 1e-4 x variance_scale) and its arnold/version signature (docs/interop.md).
std::string arnold_frame(float variance_scale, unsigned seed = 7)
{
    const ForeignNames arnold = {"", "volume_direct", "volume_indirect", "A"};
    ImageBuf in               = foreign_render(arnold, 24, 16, seed);
    in.specmod().attribute("arnold/version", "Arnold 7.5.0.0 [test]");
    ImageSpec spec(24, 16, 6, TypeFloat);
    spec.channelnames = {"volume_direct_variance.R",   "volume_direct_variance.G",
                         "volume_direct_variance.B",   "volume_indirect_variance.R",
                         "volume_indirect_variance.G", "volume_indirect_variance.B"};
    ImageBuf variance(spec);
    ImageBufAlgo::fill(variance, {1e-4f * variance_scale});
    ImageBuf with_variance;
    REQUIRE(ImageBufAlgo::channel_append(with_variance, in, variance));
    with_variance.specmod().extra_attribs = in.spec().extra_attribs;
    return write_scratch(with_variance,
                         Strutil::fmt::format("arnold_{}_{}.exr", variance_scale, seed));
}

} // namespace

TEST_CASE("an Arnold frame's variance AOVs are what the volume filter weighs by",
          "[production]")
{
    // With gkrender's guides joined unprefixed, as a real Arnold frame has them.
    const std::string guides = test::scratch("arnold_guides.exr");
    REQUIRE(test::gkrender("--res 24x16 --spp 4 --guides-only -o " + guides).status == 0);
    std::vector<std::vector<float>> indirect;
    for (float scale : {1.0f, 1e4f}) {
        const std::string out =
            test::scratch(Strutil::fmt::format("arnold_{}_dn.exr", scale));
        test::RunResult r = test::gkdenoise("-v " + arnold_frame(scale) + " " + guides +
                                            " --chappend --denoise -o " + out);
        INFO(r.output);
        REQUIRE(r.status == 0);
        CHECK_THAT(r.output, Catch::Contains("is an Arnold render") &&
                                 Catch::Contains("arnold/version"));
        const ImageBuf result = read_back(out);
        CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "volume");
        indirect.push_back(layer_pixels(result, "volume_indirect_denoised"));
    }
    // A variance 10^4 times larger weighs the pixels otherwise: it was read.
    CHECK(indirect[0] != indirect[1]);
}

TEST_CASE(
    "two Arnold renders merged by --halves are weighed by the variance of their mean",
    "[production]")
{
    // Each render's own variance AOVs are one render's; --halves writes the
    // variance of the two renders' mean, which the volume filter must take.
    // So scaling the renders' variance AOVs by 10^4 changes nothing.
    const std::string guides = test::scratch("arnold_halves_guides.exr");
    REQUIRE(test::gkrender("--res 24x16 --spp 4 --guides-only -o " + guides).status == 0);
    std::vector<std::vector<float>> indirect;
    for (float scale : {1.0f, 1e4f}) {
        const std::string out =
            test::scratch(Strutil::fmt::format("arnold_halves_{}_dn.exr", scale));
        test::RunResult r =
            test::gkdenoise(arnold_frame(scale, 7) + " " + arnold_frame(scale, 8) +
                            " --halves " + guides + " --chappend --denoise -o " + out);
        INFO(r.output);
        REQUIRE(r.status == 0);
        const ImageBuf result = read_back(out);
        CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "volume");
        indirect.push_back(layer_pixels(result, "volume_indirect_denoised"));
    }
    CHECK(indirect[0] == indirect[1]);
}
