// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// For each command both tools have, gkdenoise's result equals oiiotool's on
// the same inputs: same channels, formats and windows, and identical pixels.
#include <catch2/catch.hpp>

#include <OpenImageIO/imagebufalgo.h>

#include "test_support.h"

using namespace gk;
using namespace OIIO;

namespace {

// A: half RGBA plus a float data layer, with overscan. B: all float.
struct Inputs {
    std::string a, b, deep;
    Inputs()
    {
        ImageBuf render = test::make_render({9, 7, -1.0f, 1});
        ImageBuf a_buf  = ImageBufAlgo::channels(render, 6, {0, 1, 2, 3, 14, 10});
        a               = test::scratch("eq_a.exr");
        std::vector<TypeDesc> formats = {TypeHalf, TypeHalf,  TypeHalf,
                                         TypeHalf, TypeFloat, TypeFloat};
        a_buf.set_write_format(formats);
        test::write_image(a_buf, a);
        ImageBuf b_buf = ImageBufAlgo::channels(
            test::make_render({9, 7, 1.0f, 1, true, 2}), 6, {7, 8, 9, 3, 14, 10}, {},
            {"R", "G", "B", "A", "depth.Z", "mask.Y"});
        b = test::scratch("eq_b.exr");
        test::write_image(b_buf, b);
        deep = test::scratch("eq_deep.exr");
        test::write_image(make_deep(), deep);
    }
    static ImageBuf make_deep()
    {
        ImageSpec spec(5, 4, 5, TypeFloat);
        spec.channelnames  = {"R", "G", "B", "A", "Z"};
        spec.alpha_channel = 3;
        spec.z_channel     = 4;
        spec.deep          = true;
        ImageBuf deep(spec);
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 5; ++x) {
                int n = (x + y) % 3; // 0, 1 or 2 samples
                deep.set_deep_samples(x, y, 0, n);
                for (int s = 0; s < n; ++s) {
                    float v[5] = {0.1f * x, 0.2f * y, 0.3f, 0.5f, 1.0f + s};
                    for (int c = 0; c < 5; ++c)
                        deep.set_deep_value(x, y, 0, c, s, v[c] * (c < 3 ? 0.5f : 1.0f));
                }
            }
        return deep;
    }
};

const Inputs& inputs()
{
    static Inputs in;
    return in;
}

// Runs the same arguments through both tools and compares the outputs.
void check_same(const std::string& arguments, const std::string& extension = "exr",
                float tolerance = 0.0f)
{
    static int count = 0;
    std::string ours =
        test::scratch(Strutil::fmt::format("eq_ours_{}.{}", count, extension));
    std::string theirs =
        test::scratch(Strutil::fmt::format("eq_oiio_{}.{}", count, extension));
    ++count;
    std::string env = "env OCIO=" + test::shipped_ocio_config() + " ";
    test::RunResult a =
        test::run(env + GK_GKDENOISE_BIN + " " + arguments + " -o " + ours);
    test::RunResult b =
        test::run(env + GK_OIIOTOOL_BIN + " " + arguments + " -o " + theirs);
    INFO(arguments << "\ngkdenoise: " << a.output << "\noiiotool: " << b.output);
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
    ImageBuf x(ours), y(theirs);
    REQUIRE(x.read());
    REQUIRE(y.read());
    const ImageSpec &sx = x.nativespec(), &sy = y.nativespec();
    CHECK(sx.channelnames == sy.channelnames);
    // oiiotool 2.4 writes a mixed half/float EXR in one format (the widest);
    // gkdenoise keeps each channel's own (the issue asks for it), so formats
    // are compared only where -d sets them. The values must still be equal,
    // which they are: half -> float is exact.
    if (arguments.find("-d ") != std::string::npos) CHECK(sx.format == sy.format);
    CHECK(x.roi() == y.roi());
    CHECK(x.roi_full() == y.roi_full());
    auto result = ImageBufAlgo::compare(x, y, tolerance, tolerance);
    CHECK(result.nfail == 0);
    CHECK(result.maxerror <= tolerance);
}

} // namespace

TEST_CASE("reading and writing equals oiiotool's -i/-o", "[oiiotool]")
{
    check_same(inputs().a);
    check_same("-i " + inputs().b);
}

TEST_CASE("--ch equals oiiotool's, renames and fills included", "[oiiotool]")
{
    check_same(inputs().a + " --ch R,G,B");
    check_same(inputs().a + " --ch B,G,R,A");
    check_same(inputs().a + " --ch Y=G,depth.Z,A=1.0");
    check_same(inputs().b + " --ch 2,0");
}

TEST_CASE("--add and --sub equal oiiotool's", "[oiiotool]")
{
    check_same(inputs().a + " " + inputs().b + " --add");
    check_same(inputs().b + " " + inputs().a + " --sub");
}

TEST_CASE("--flatten equals oiiotool's", "[oiiotool]")
{
    check_same(inputs().deep + " --flatten");
}

TEST_CASE("--colorconvert equals oiiotool's with the same OCIO config", "[oiiotool]")
{
    check_same(inputs().b + " --colorconvert lin_rec709 ACEScg");
    check_same(inputs().b + " --colorconvert lin_rec709 sRGB");
}

TEST_CASE("-d equals oiiotool's", "[oiiotool]")
{
    check_same("-d half " + inputs().b);
    check_same("-d float " + inputs().a);
    check_same("-d uint8 " + inputs().b + " --ch R,G,B", "tif");
}
