// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Colour: the OCIO config choice, the XYZ space choice and the exact CIE Lab.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "denoise/color.h"
#include "test_support.h"

using namespace gk;

namespace {

std::unique_ptr<ColorContext> shipped()
{
    std::string error;
    auto ctx = ColorContext::load(test::shipped_ocio_config(), error);
    INFO(error);
    REQUIRE(ctx);
    return ctx;
}

std::vector<float> to_lab(const ColorContext& ctx, const std::string& space,
                          std::vector<float> rgb)
{
    std::string error;
    INFO(error);
    REQUIRE(rgb_to_lab(ctx, space, "cie_xyz_d65_interchange", rgb.data(),
                       long(rgb.size() / 3), 1, error));
    return rgb;
}

} // namespace

TEST_CASE("Lab of the D65 white is (100, 0, 0)", "[color]")
{
    std::vector<float> white = {float(kD65WhiteX), float(kD65WhiteY), float(kD65WhiteZ)};
    xyz_to_lab(white.data(), 1);
    CHECK(white[0] == Approx(100.0f).margin(1e-4));
    CHECK(white[1] == Approx(0.0f).margin(1e-4));
    CHECK(white[2] == Approx(0.0f).margin(1e-4));

    // Linear Rec.709 (1,1,1) is that white through the shipped config.
    auto ctx = shipped();
    auto lab = to_lab(*ctx, "lin_rec709", {1, 1, 1});
    CHECK(lab[0] == Approx(100.0f).margin(1e-3));
    CHECK(lab[1] == Approx(0.0f).margin(1e-3));
    CHECK(lab[2] == Approx(0.0f).margin(1e-3));
}

TEST_CASE("sRGB primaries have their published Lab values", "[color]")
{
    // Published (Lindbloom, D65): red 53.2408 80.0925 67.2032, green 87.7347
    // -86.1827 83.1793. Tolerance 0.05: Lindbloom's white is ASTM E308's
    // Z = 1.08883, ours the Rec.709 chromaticity's 1.08906, which moves b*
    // by about 0.02.
    auto ctx = shipped();
    auto lab = to_lab(*ctx, "sRGB", {1, 0, 0, 0, 1, 0});
    CHECK(lab[0] == Approx(53.2408).margin(0.05));
    CHECK(lab[1] == Approx(80.0925).margin(0.05));
    CHECK(lab[2] == Approx(67.2032).margin(0.05));
    CHECK(lab[3] == Approx(87.7347).margin(0.05));
    CHECK(lab[4] == Approx(-86.1827).margin(0.05));
    CHECK(lab[5] == Approx(83.1793).margin(0.05));
}

TEST_CASE("an 18% grey has L* = 116 * 0.18^(1/3) - 16", "[color]")
{
    auto ctx = shipped();
    auto lab = to_lab(*ctx, "lin_rec709", {0.18f, 0.18f, 0.18f, 0.001f, 0.001f, 0.001f});
    CHECK(lab[0] == Approx(116.0 * std::cbrt(0.18) - 16.0).epsilon(1e-5));
    // Below (6/29)^3 the linear segment: L* = 903.3 * Y.
    CHECK(lab[3] == Approx(0.001 * 24389.0 / 27.0).epsilon(1e-4));
}

TEST_CASE("the Lab round trip through OCIO returns the input to 1e-5, HDR values too",
          "[color]")
{
    auto ctx = shipped();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(0.0f, 1.0f);
    std::vector<float> rgb;
    for (float scale : {0.001f, 0.1f, 1.0f, 16.0f, 1000.0f})
        for (int i = 0; i < 60; ++i) // 20 pixels per scale
            rgb.push_back(scale * value(rng));
    for (const std::string space : {"lin_rec709", "ACEScg", "ACES2065-1"}) {
        std::vector<float> back = rgb;
        std::string error;
        REQUIRE(rgb_to_lab(*ctx, space, "CIE-XYZ-D65", back.data(), long(back.size() / 3),
                           1, error));
        REQUIRE(lab_to_rgb(*ctx, space, "CIE-XYZ-D65", back.data(), long(back.size() / 3),
                           1, error));
        for (size_t p = 0; p < rgb.size(); p += 3) {
            float largest = std::max({rgb[p], rgb[p + 1], rgb[p + 2]});
            for (int c = 0; c < 3; ++c) {
                INFO(space << " pixel " << p / 3 << " channel " << c);
                // Relative to the pixel's largest component: a dim channel of
                // a bright pixel inherits the float error of the bright ones.
                CHECK(std::abs(back[p + c] - rgb[p + c]) <= 1e-5f * largest);
            }
        }
    }
}

TEST_CASE("Lab above the white (HDR) is not clamped", "[color]")
{
    std::vector<float> xyz = {float(4 * kD65WhiteX), 4.0f, float(4 * kD65WhiteZ)};
    xyz_to_lab(xyz.data(), 1);
    CHECK(xyz[0] == Approx(116.0 * std::cbrt(4.0) - 16.0).epsilon(1e-6));
    lab_to_xyz(xyz.data(), 1);
    CHECK(xyz[1] == Approx(4.0f).epsilon(1e-6));
}

TEST_CASE("the config is --colorconfig, else $OCIO, else the shipped one", "[color]")
{
    CHECK(ColorContext::choose_config_path("given.ocio") == "given.ocio");
    ::setenv("OCIO", "/from/env.ocio", 1);
    CHECK(ColorContext::choose_config_path("") == "/from/env.ocio");
    ::unsetenv("OCIO");
    std::string fallback = ColorContext::choose_config_path("");
    CHECK_THAT(fallback, Catch::EndsWith("/../share/gkdenoise/ocio/config.ocio"));
    CHECK(test::file_exists(fallback));
}

TEST_CASE("the XYZ space is the interchange role, else xyz=, else an error naming both",
          "[color]")
{
    std::ifstream in(test::shipped_ocio_config());
    std::stringstream text;
    for (std::string line; std::getline(in, line);)
        if (line.find("cie_xyz_d65_interchange") == std::string::npos)
            text << line << "\n";
    std::string path = test::scratch("no_xyz_role.ocio");
    std::ofstream(path) << text.str();

    std::string error, space;
    auto ctx = ColorContext::load(path, error);
    REQUIRE(ctx);
    CHECK_FALSE(ctx->xyz_colorspace("", space, error));
    CHECK_THAT(error, Catch::Contains("cie_xyz_d65_interchange") &&
                          Catch::Contains("--denoise:xyz="));
    CHECK(ctx->xyz_colorspace("CIE-XYZ-D65", space, error));
    CHECK(space == "CIE-XYZ-D65");
    CHECK(shipped()->xyz_colorspace("ignored", space, error));
    CHECK(space == "cie_xyz_d65_interchange");
}

TEST_CASE("an unknown image colour space names the closest known one", "[color]")
{
    std::string error, space;
    CHECK_FALSE(shipped()->image_colorspace("lin_rec790", "", space, error));
    CHECK_THAT(error, Catch::Contains("did you mean 'lin_rec709'"));
    CHECK(shipped()->image_colorspace("", "", space, error));
    CHECK(space == "scene_linear");
}
