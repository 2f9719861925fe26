// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Errors and messages of the real gkdenoise binary: each is a clear message,
// a non-zero exit status, and no output file.
#include <filesystem>
#include <limits>

#include <catch2/catch.hpp>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>

#include "test_support.h"

using namespace gk;
using namespace OIIO;

namespace {

std::string render_file(const std::string& name, const test::RenderOptions& options = {})
{
    std::string path = test::scratch(name);
    test::write_image(test::make_render(options), path);
    return path;
}

// Runs gkdenoise and checks that it failed cleanly: non-zero exit, the
// message, the command line with a marked token, and no `output` file.
void check_refused(const std::string& arguments, const std::string& output,
                   const std::string& message)
{
    test::RunResult r = test::gkdenoise(arguments);
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("gkdenoise: error") &&
                             Catch::Contains(message) && Catch::Contains("^"));
    CHECK_FALSE(test::file_exists(output));
}

} // namespace

TEST_CASE("a missing layer is an error listing the layers present", "[errors]")
{
    test::RenderOptions options;
    options.with_gradient      = false;
    std::string in             = render_file("no_gradient.exr", options),
                out            = test::scratch("ng_out.exr");
    const std::string gradient = in + " --denoise:filter=gradient -o " + out;
    check_refused(gradient, out, "has no layer 'gradient'");
    check_refused(gradient, out, "indirect, mask");
    check_refused(gradient, out, "pass --denoise:gradient=NAME");
    check_refused(gradient, out, "filter=bilateral");
}

TEST_CASE("without a gradient --denoise falls back to the bilateral and says why",
          "[errors]")
{
    test::RenderOptions options;
    options.with_gradient = false;
    std::string in        = render_file("no_gradient_default.exr", options),
                out       = test::scratch("ngd_out.exr");
    test::RunResult r     = test::gkdenoise(in + " --denoise:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("no layer 'gradient'") &&
                             Catch::Contains("filter=bilateral"));
    ImageBuf result(out);
    REQUIRE(result.read());
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "bilateral");
}

TEST_CASE("a layer with the wrong channel count is an error", "[errors]")
{
    std::string in  = render_file("good.exr");
    std::string two = test::scratch("two_channel_gradient.exr");
    // Rename gradient.Z away so the layer has two channels.
    ImageBuf src = test::make_render();
    src.specmod().channelnames[src.spec().channelindex("gradient.Z")] = "other.Z";
    test::write_image(src, two);
    std::string out = test::scratch("cc_out.exr");
    check_refused(two + " --denoise -o " + out, out, "layer 'gradient' has 2 channel(s)");
}

TEST_CASE("a NaN returned by a plugin is refused, naming the plugin, and nothing written",
          "[errors]")
{
    const std::string in  = render_file("for_poison.exr"),
                      out = test::scratch("poison.exr");
    test::RunResult r     = test::gkdenoise(in + " --denoise:filter=poison -o " + out,
                                            std::string("GKDENOISE_PLUGIN_PATH=") +
                                                GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("filter 'poison'") &&
                             Catch::Contains("1 non-finite value") &&
                             Catch::Contains("x=5, y=0"));
    CHECK_FALSE(test::file_exists(out));
}

TEST_CASE("a plugin's finite Lab that is no colour, or a NaN written into its input, "
          "is refused",
          "[errors]")
{
    const std::string in = render_file("for_scribble.exr");
    for (const auto& [plugin, message] :
         {std::pair<std::string, std::string>{"huge_lab", "convert to non-finite RGB"},
          {"scribble", "wrote non-finite values into its input layer 'indirect_lab'"}}) {
        const std::string out = test::scratch(plugin + ".exr");
        test::RunResult r     = test::gkdenoise(
                in + " --denoise:filter=" + plugin + " -o " + out,
                std::string("GKDENOISE_PLUGIN_PATH=") + GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
        INFO(r.output);
        CHECK(r.status != 0);
        CHECK_THAT(r.output, Catch::Contains("filter '" + plugin + "'") &&
                                 Catch::Contains(message));
        CHECK_FALSE(test::file_exists(out));
    }
}

TEST_CASE("NaN in the layers --denoise copies is repaired with a warning naming them",
          "[errors]")
{
    // direct, the depth and the variance are copied to the output as read.
    ImageBuf src    = test::make_render({32, 32});
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (const char* channel : {"direct.G", "depth.Z", "variance.R"}) {
        const int c = src.spec().channelindex(channel);
        REQUIRE(c >= 0);
        ImageBufAlgo::fill(src, {nan}, ROI(3, 4, 2, 3, 0, 1, c, c + 1));
    }
    const std::string in  = test::scratch("nan_copied.exr"),
                      out = test::scratch("nan_copied_out.exr");
    test::write_image(src, in);
    test::RunResult r = test::gkdenoise(in + " --denoise -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    // direct, which the filter reads, is reported once, when it is read.
    CHECK_THAT(r.output, Catch::Contains("1 non-finite pixel(s) in layer 'direct'") &&
                             Catch::Contains("2 non-finite value(s) in channel(s) "
                                             "depth.Z, variance.R, copied"));
    ImageBuf result(out);
    // A depth's NaN becomes +Inf, "no surface"; every other value is finite.
    const ImageBufAlgo::PixelStats stats = ImageBufAlgo::computePixelStats(result);
    for (int c = 0; c < result.nchannels(); ++c) {
        INFO(result.spec().channel_name(c));
        CHECK(stats.nancount[c] == 0);
        CHECK(stats.infcount[c] == (result.spec().channel_name(c) == "depth.Z" ? 1 : 0));
    }
}

TEST_CASE("a plugin that crashes in run is named, and leaves no output or temporary",
          "[errors]")
{
    const std::string in  = render_file("for_crash.exr"),
                      out = test::scratch("crash_dir/crashed.exr");
    REQUIRE(OIIO::Filesystem::create_directory(test::scratch("crash_dir")));
    test::RunResult r = test::gkdenoise(in + " --denoise:filter=crash -o " + out,
                                        std::string("GKDENOISE_PLUGIN_PATH=") +
                                            GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("crashed in filter plugin 'crash'") &&
                             Catch::Contains("crash.so") && Catch::Contains("SIGSEGV"));
    std::vector<std::string> left; // the output and its temporary both absent
    OIIO::Filesystem::get_directory_entries(test::scratch("crash_dir"), left);
    CHECK(left.empty());
}

TEST_CASE("a yes/no modifier takes true and false, and refuses other words", "[errors]")
{
    const std::string in = render_file("for_info.exr");
    test::RunResult yes  = test::gkdenoise(in + " --info:verbose=true");
    CHECK(yes.status == 0);
    CHECK_THAT(yes.output, Catch::Contains("gkrender:spp"));
    check_refused(in + " --info:verbose=maybe", test::scratch("none"),
                  "'verbose=maybe' is not a yes/no value");
}

TEST_CASE("--list-filters lists every filter that loads and reports the broken ones",
          "[errors]")
{
    test::RunResult r =
        test::gkdenoise("--list-filters", std::string("GKDENOISE_PLUGIN_PATH=") +
                                              GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("warning") &&
                             Catch::Contains("version_one.so") &&
                             Catch::Contains("from_the_future.so"));
    for (const char* name : {"tiny", "volume", "gradient", "bilateral"})
        CHECK_THAT(r.output, Catch::Contains(name));
}

TEST_CASE("a sigma of zero or less is an error naming the parameter", "[errors]")
{
    std::string in = render_file("sigma.exr"), out = test::scratch("sigma_out.exr");
    check_refused(in + " --denoise:radius=2:sigma_d=0 -o " + out, out, "sigma_d");
    check_refused(in + " --denoise:radius=2:sigma_l=-1 -o " + out, out, "sigma_l");
}

TEST_CASE("a window larger than the image is an error", "[errors]")
{
    std::string in  = render_file("small.exr", {8, 10});
    std::string out = test::scratch("small_out.exr");
    check_refused(in + " --denoise -o " + out, out, "window 13x13 (radius=6) is larger");
}

TEST_CASE("an unwritable output is refused before any filtering", "[errors]")
{
    // The input also lacks a layer: had --denoise run first, that would be
    // the error reported.
    test::RenderOptions options;
    options.with_gradient = false;
    std::string in        = render_file("unwritable.exr", options);
    std::string out       = test::scratch("no/such/dir/out.exr");
    check_refused(in + " --denoise:radius=2 -o " + out, out, "does not exist");
    test::RunResult r = test::gkdenoise(in + " --denoise:radius=2 -o " + out);
    CHECK_THAT(r.output, Catch::Contains("cannot write") && !Catch::Contains("no layer"));
}

TEST_CASE("a misspelled command or modifier names the closest spelling", "[errors]")
{
    std::string in = render_file("typo.exr"), out = test::scratch("typo_out.exr");
    check_refused(in + " --denoize -o " + out, out, "did you mean '--denoise'");
    check_refused(in + " --denoise:filter=gradient:sigma_dd=2 -o " + out, out,
                  "did you mean 'sigma_d'");
    check_refused(in + " --denoise:radiuss=2 -o " + out, out, "did you mean 'radius'");
    // OIIO writes zip for a compression it does not know; we refuse it.
    check_refused(in + " --compression pizz -o " + out, out, "did you mean 'piz'");
    check_refused(in + " -o:compression=dwaa:x " + out, out,
                  "level that is not an integer");
    check_refused(in + " --denoise:filter=gradiant -o " + out, out, "gradient");
    check_refused(in + " --add:foo=1 -o " + out, out, "--add has no modifier 'foo'");
}

TEST_CASE("-o with an empty stack is an error", "[errors]")
{
    std::string out = test::scratch("empty_out.exr");
    check_refused("-o " + out, out, "stack is empty");
}

TEST_CASE("images left unused on the stack are warned about", "[errors]")
{
    std::string a = render_file("unused_a.exr"), b = render_file("unused_b.exr");
    test::RunResult r =
        test::gkdenoise(a + " " + b + " -o " + test::scratch("unused_o.exr"));
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("warning") && Catch::Contains(a) &&
                             Catch::Contains("unused"));
}

TEST_CASE("a denoised file has the filtered layer and names its filter", "[binary]")
{
    std::string in    = render_file("ok.exr", {16, 12, -1.0f, 2});
    std::string out   = test::scratch("ok_out.exr");
    test::RunResult r = test::gkdenoise(in + " --denoise:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    ImageBuf result(out);
    REQUIRE(result.read());
    CHECK(result.spec().channelindex("indirect_denoised.G") >= 0);
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "gradient");
    CHECK(result.spec().x == -2);
    CHECK(result.spec().full_width == 16);
}

TEST_CASE("an unknown GKDENOISE_ISA is refused, not read as the baseline", "[binary]")
{
    std::string in  = render_file("isa.exr", {24, 20, 1.0f});
    std::string out = test::scratch("isa_out.exr");
    for (const char* cap : {"native", "X86-64-V3"}) {
        test::RunResult r = test::gkdenoise("--list-filters " + in + " -o " + out,
                                            std::string("GKDENOISE_ISA=") + cap);
        INFO(r.output);
        CHECK(r.status != 0);
        CHECK_THAT(r.output, Catch::Contains(std::string("GKDENOISE_ISA='") + cap +
                                             "' is not an ISA level"));
        CHECK_FALSE(test::file_exists(out));
    }
    test::RunResult ok = test::gkdenoise("--list-filters", "GKDENOISE_ISA=x86-64-v3");
    CHECK(ok.status == 0);
}

TEST_CASE("without filter=, an input lacking the volume filter's layers gets gradient",
          "[binary]")
{
    // make_render writes the layers of the paper's filters, no half buffers
    // or guides, as a render from another renderer would.
    std::string in    = render_file("foreign.exr", {24, 20, 1.0f});
    std::string out   = test::scratch("foreign_out.exr");
    test::RunResult r = test::gkdenoise(in + " --denoise -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output,
               Catch::Contains("has no layers 'guide_direct', 'guide_indirect'") &&
                   Catch::Contains("gkrender --guides-only renders them") &&
                   Catch::Contains("denoising with filter=gradient"));
    ImageBuf result(out);
    REQUIRE(result.read());
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "gradient");
}

TEST_CASE("a parameter only gradient takes, given without filter=, selects gradient",
          "[binary]")
{
    // Scripts written when gradient was the default keep working, with a
    // warning that names the parameter.
    std::string in    = render_file("old_script.exr", {16, 12, 1.0f});
    std::string out   = test::scratch("old_script_out.exr");
    test::RunResult r = test::gkdenoise(in + " --denoise:sigma_g=2:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("'sigma_g' is a parameter of gradient"));
    ImageBuf result(out);
    REQUIRE(result.read());
    CHECK(result.spec().get_string_attribute("gkdenoise:filter") == "gradient");
    CHECK_THAT(result.spec().get_string_attribute("gkdenoise:params"),
               Catch::Contains("sigma_g=2"));
}

TEST_CASE("--list-filters lists the volume filter and the four filters of the paper",
          "[binary]")
{
    test::RunResult r = test::gkdenoise("--list-filters");
    CHECK(r.status == 0);
    for (const char* name :
         {"volume", "bilateral", "extbilateral", "trilateral", "gradient"})
        CHECK_THAT(r.output, Catch::Contains(name));
}

TEST_CASE("a frame sequence runs the chain once per frame", "[binary]")
{
    for (int frame : {1, 2})
        render_file(Strutil::fmt::format("seq.{:04d}.exr", frame),
                    {8, 8, 1.0f, 0, true, unsigned(frame)});
    test::RunResult r = test::gkdenoise(test::scratch("seq.#.exr") + " --ch R,G,B -o " +
                                        test::scratch("seq_out.#.exr") + " --frames 1-2");
    INFO(r.output);
    REQUIRE(r.status == 0);
    for (int frame : {1, 2}) {
        ImageBuf in(test::scratch(Strutil::fmt::format("seq.{:04d}.exr", frame)));
        ImageBuf out(test::scratch(Strutil::fmt::format("seq_out.{:04d}.exr", frame)));
        REQUIRE(out.read());
        CHECK(out.nchannels() == 3);
        CHECK(ImageBufAlgo::compare(ImageBufAlgo::channels(in, 3, {}), out, 0, 0)
                  .maxerror == 0);
    }
}

TEST_CASE("a sequence with a missing frame fails before any frame is written, naming it",
          "[errors]")
{
    for (int frame : {1, 2, 4})
        render_file(Strutil::fmt::format("gap.{:04d}.exr", frame), {8, 8});
    const std::string out = test::scratch("gap_out.#.exr");
    test::RunResult r = test::gkdenoise(test::scratch("gap.#.exr") + " --ch R,G,B -o " +
                                        out + " --frames 1-4");
    INFO(r.output);
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("(frame 3)") &&
                             Catch::Contains("gap.0003.exr") &&
                             Catch::Contains("no such file"));
    CHECK_FALSE(test::file_exists(test::scratch("gap_out.0001.exr")));
}

TEST_CASE("options apply to each frame from where they stand, not from the last frame",
          "[binary]")
{
    for (int frame : {1, 2})
        render_file(Strutil::fmt::format("opt.{:04d}.exr", frame), {8, 8});
    // -d half comes after the first -o: that output stays float in every frame.
    test::RunResult r = test::gkdenoise(
        test::scratch("opt.#.exr") + " -o " + test::scratch("opt_float.#.exr") +
        " -d half -o " + test::scratch("opt_half.#.exr") + " --frames 1-2");
    INFO(r.output);
    REQUIRE(r.status == 0);
    for (int frame : {1, 2}) {
        ImageBuf f(test::scratch(Strutil::fmt::format("opt_float.{:04d}.exr", frame)));
        ImageBuf h(test::scratch(Strutil::fmt::format("opt_half.{:04d}.exr", frame)));
        REQUIRE(f.init_spec(f.name(), 0, 0));
        REQUIRE(h.init_spec(h.name(), 0, 0));
        INFO("frame " << frame);
        CHECK(f.nativespec().format == TypeFloat);
        CHECK(h.nativespec().format == TypeHalf);
    }
}

TEST_CASE("--chappend joins a render and its guides; a channel in both is refused",
          "[binary]")
{
    ImageBuf render       = test::make_render({8, 6});
    ImageBuf beauty       = ImageBufAlgo::channels(render, 4, {0, 1, 2, 3});
    int m                 = render.spec().channelindex("mask.Y");
    ImageBuf guides       = ImageBufAlgo::channels(render, 1, {m});
    const std::string a   = test::scratch("ca_beauty.exr"),
                      b   = test::scratch("ca_guides.exr"),
                      out = test::scratch("ca_out.exr");
    test::write_image(beauty, a);
    test::write_image(guides, b);
    test::RunResult r = test::gkdenoise(a + " " + b + " --chappend -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    ImageBuf joined(out);
    REQUIRE(joined.read());
    CHECK(joined.spec().channelnames ==
          std::vector<std::string>{"R", "G", "B", "A", "mask.Y"});
    CHECK(joined.getchannel(3, 2, 0, 4) == render.getchannel(3, 2, 0, m));
    const std::string clash = test::scratch("ca_clash.exr");
    check_refused(a + " " + a + " --chappend -o " + clash, clash,
                  "channel 'R' is in both");
}

TEST_CASE("--deepmatch hands a flat denoise to the deep samples of the same render",
          "[binary]")
{
    const ImageBuf flat = test::make_render({10, 8, 1.0f});
    const std::string f = test::scratch("dm_flat.exr"), d = test::scratch("dm_deep.exr"),
                      out = test::scratch("dm_out.exr"),
                      ref = test::scratch("dm_ref.exr");
    test::write_image(flat, f);
    test::write_image(test::make_deep_render(flat), d);
    test::RunResult r = test::gkdenoise(
        d + " " + f + " --denoise:filter=bilateral:radius=2 --deepmatch -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    REQUIRE(
        test::gkdenoise(f + " --denoise:filter=bilateral:radius=2 -o " + ref).status ==
        0);
    ImageBuf deep_out(out), flat_ref(ref);
    REQUIRE(deep_out.read());
    REQUIRE(flat_ref.read());
    REQUIRE(deep_out.deep());
    const ImageBuf flattened = ImageBufAlgo::flatten(deep_out);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 10; ++x)
            for (int c = 0; c < 3; ++c)
                if (x != 2) // empty pixels stay empty
                    CHECK(flattened.getchannel(x, y, 0, c) ==
                          Approx(flat_ref.getchannel(x, y, 0, c)).margin(1e-3));
    const std::string bad = test::scratch("dm_bad.exr");
    check_refused(f + " " + f + " --deepmatch -o " + bad, bad,
                  "needs a deep image under a flat one");
}

TEST_CASE("--threads 1 runs the whole chain on one core", "[binary]")
{
    // CPU time can exceed wall time only with more than one thread busy;
    // the check holds on a loaded machine too (it can only pass more easily).
    const std::string in  = test::scratch("threads_in.exr"),
                      out = test::scratch("threads_out.exr");
    REQUIRE(test::gkrender("--res 160x160 --spp 4 -o " + in).status == 0);
    test::RunResult r =
        test::run("bash -c \"TIMEFORMAT='%R %U %S'; time env -u OCIO " GK_GKDENOISE_BIN
                  " -q --threads 1 " +
                  in + " --denoise -o " + out + "\"");
    INFO(r.output);
    REQUIRE(r.status == 0);
    double real = 0, user = 0, sys = 0;
    std::string text = r.output;
    while (!text.empty() && text.back() == '\n')
        text.pop_back();
    const std::string last = text.substr(text.rfind('\n') + 1); // npos + 1 is 0
    REQUIRE(std::sscanf(last.c_str(), "%lf %lf %lf", &real, &user, &sys) == 3);
    CHECK(user + sys <= 1.15 * real + 0.05);
}

TEST_CASE("--rmslab prints eq. 3 and writes the per-pixel Delta E", "[binary]")
{
    // Neutral greys: a* = b* = 0, so the distance is the L* difference,
    // 100 - (116 * 0.18^(1/3) - 16).
    auto grey = [](float level, const std::string& name) {
        ImageBuf buf(ImageSpec(6, 4, 3, TypeFloat));
        const float value[3] = {level, level, level};
        ImageBufAlgo::fill(buf, value);
        buf.specmod().attribute("oiio:ColorSpace", "lin_rec709");
        test::write_image(buf, test::scratch(name));
        return test::scratch(name);
    };
    std::string a = grey(1.0f, "white.exr"), b = grey(0.18f, "grey18.exr");
    std::string err_image = test::scratch("deltaE.exr");
    test::RunResult r     = test::gkdenoise(a + " " + b + " --rmslab:out=" + err_image);
    INFO(r.output);
    REQUIRE(r.status == 0);
    double expected = 100.0 - (116.0 * std::cbrt(0.18) - 16.0);
    auto pos        = r.output.rfind(": ");
    REQUIRE(pos != std::string::npos);
    CHECK(std::stod(r.output.substr(pos + 2)) == Approx(expected).epsilon(1e-4));
    ImageBuf delta(err_image);
    REQUIRE(delta.read());
    CHECK(delta.getchannel(3, 2, 0, 0) == Approx(expected).epsilon(1e-4));
}

TEST_CASE("a denoised file keeps each channel's storage format", "[binary]")
{
    ImageBuf src = test::make_render();
    std::vector<TypeDesc> formats(src.nchannels(), TypeHalf);
    formats[src.spec().channelindex("depth.Z")] = TypeFloat;
    src.set_write_format(formats);
    std::string in = test::scratch("half.exr"), out = test::scratch("half_out.exr");
    test::write_image(src, in);
    test::RunResult r = test::gkdenoise(in + " --denoise:radius=2 -o " + out);
    INFO(r.output);
    REQUIRE(r.status == 0);
    ImageBuf result(out);
    REQUIRE(result.read());
    const ImageSpec& spec = result.nativespec();
    CHECK(spec.channelformat(spec.channelindex("depth.Z")) == TypeFloat);
    CHECK(spec.channelformat(spec.channelindex("R")) == TypeHalf);
    CHECK(spec.channelformat(spec.channelindex("indirect_denoised.R")) == TypeHalf);
}

namespace {

/// make_render's image with NaN at pixel (3, 2) of `channels`.
ImageBuf render_with_nan(const test::RenderOptions& options,
                         std::initializer_list<const char*> channels)
{
    ImageBuf src = test::make_render(options);
    for (const char* channel : channels) {
        const int c = src.spec().channelindex(channel);
        REQUIRE(c >= 0);
        ImageBufAlgo::fill(src, {std::numeric_limits<float>::quiet_NaN()},
                           ROI(3, 4, 2, 3, 0, 1, c, c + 1));
    }
    return src;
}

bool has_nonfinite(const ImageBuf& image)
{
    const ImageBufAlgo::PixelStats stats = ImageBufAlgo::computePixelStats(image);
    for (int c = 0; c < image.nchannels(); ++c)
        if (stats.nancount[c] + stats.infcount[c] > 0) return true;
    return false;
}

} // namespace

TEST_CASE(
    "NaN into --halves and --deepmatch is repaired with a warning; --rmslab refuses it",
    "[errors]")
{
    test::RenderOptions first, second;
    second.seed            = 2;
    const std::string a    = test::scratch("nan_half_a.exr"),
                      b    = test::scratch("nan_half_b.exr"),
                      deep = test::scratch("nan_deep.exr");
    const ImageBuf clean_b = test::make_render(second);
    // Half buffers are made from renders without a variance layer.
    auto without_variance = [](const ImageBuf& render) {
        std::vector<int> kept;
        for (int c = 0; c < render.nchannels(); ++c)
            if (!OIIO::Strutil::starts_with(render.spec().channel_name(c), "variance."))
                kept.push_back(c);
        return ImageBufAlgo::channels(render, int(kept.size()), kept);
    };
    test::write_image(without_variance(render_with_nan(first, {"R", "indirect.G"})), a);
    test::write_image(without_variance(clean_b), b);
    test::write_image(test::make_deep_render(clean_b), deep);

    const std::string halves = test::scratch("nan_halves.exr");
    test::RunResult r        = test::gkdenoise(a + " " + b + " --halves -o " + halves);
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("--halves: '" + a + "' has 2 NaN or Inf"));
    ImageBuf merged(halves);
    REQUIRE(merged.read());
    CHECK_FALSE(has_nonfinite(merged));

    const std::string matched = test::scratch("nan_matched.exr");
    r = test::gkdenoise(deep + " " + a + " --deepmatch -o " + matched);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("--deepmatch: '" + a + "' has 2 NaN or Inf"));
    ImageBuf deep_out(matched);
    REQUIRE(deep_out.read());
    CHECK_FALSE(has_nonfinite(ImageBufAlgo::flatten(deep_out)));

    r = test::gkdenoise(a + " " + b + " --rmslab");
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("--rmslab: '" + a + "' has 2 NaN or Inf") &&
                             !Catch::Contains("nan\n"));
}

TEST_CASE(
    "an --info reads the header only: a truncated file is described; parts are named",
    "[errors]")
{
    const std::string whole = test::scratch("info_whole.exr"),
                      cut   = test::scratch("info_truncated.exr");
    test::write_image(test::make_render({64, 64}), whole);
    REQUIRE(OIIO::Filesystem::copy(whole, cut));
    std::filesystem::resize_file(cut, std::filesystem::file_size(whole) / 2);
    test::RunResult r = test::gkdenoise(cut + " --info");
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("64 x   64") && Catch::Contains("indirect.G"));
    // A command that needs the pixels still reads them, and fails clearly.
    r = test::gkdenoise(cut + " --info -o " + test::scratch("info_out.exr"));
    CHECK(r.status != 0);
    CHECK_THAT(r.output, Catch::Contains("cannot read '" + cut + "'"));

    const std::string parts = test::scratch("info_parts.exr");
    ImageBuf first(whole), second(whole);
    REQUIRE(first.read());
    REQUIRE(second.read());
    auto out = OIIO::ImageOutput::create(parts);
    REQUIRE(out);
    const ImageSpec specs[2] = {first.spec(), second.spec()};
    REQUIRE(out->open(parts, 2, specs));
    REQUIRE(first.write(out.get()));
    REQUIRE(out->open(parts, specs[1], OIIO::ImageOutput::AppendSubimage));
    REQUIRE(second.write(out.get()));
    REQUIRE(out->close());
    r = test::gkdenoise(parts + " --info");
    CHECK(r.status == 0);
    CHECK_THAT(r.output,
               Catch::Contains("has 2 parts") && Catch::Contains("reads the first"));
}

TEST_CASE("a plugin that calls exit() or throws from run fails the run, named",
          "[errors]")
{
    const std::string in = render_file("for_exit.exr");
    for (const auto& [plugin, message] :
         {std::pair<std::string, std::string>{"exits", "exit() was called in filter "
                                                       "plugin 'exits'"},
          {"throws", "filter 'throws' (" + std::string(GK_TEST_OUT_OF_TREE_PLUGIN_DIR) +
                         "/throws.so) let an exception out of run: boom across the C "
                         "ABI"}}) {
        const std::string out = test::scratch(plugin + "_out.exr");
        test::RunResult r     = test::gkdenoise(
                in + " --denoise:filter=" + plugin + " -o " + out,
                std::string("GKDENOISE_PLUGIN_PATH=") + GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
        INFO(r.output);
        CHECK(r.status == 1);
        CHECK_THAT(r.output, Catch::Contains(message));
        CHECK_FALSE(test::file_exists(out));
    }
}
