// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Running the built filter plugins from tests, and the test images.
#pragma once

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "denoise/plugin_host.h"

namespace gk::test {

/// Which build of the plugins a registry picks: the best the CPU runs, or
/// one capped by $GKDENOISE_ISA.
enum class Variant { Default, CappedV3, ForcedBaseline };

inline const char* variant_name(Variant v)
{
    switch (v) {
    case Variant::Default:
        return "default (the best build the CPU runs)";
    case Variant::CappedV3:
        return "GKDENOISE_ISA=x86-64-v3";
    default:
        return "GKDENOISE_ISA=x86-64";
    }
}

/// A registry over the build's plugin folder, one per variant, built once.
inline const PluginRegistry& built_plugins(Variant variant = Variant::Default)
{
    auto make = [](const char* cap) {
        if (cap) setenv("GKDENOISE_ISA", cap, 1);
        auto registry = std::make_unique<PluginRegistry>(
            std::vector<std::string>{GK_TEST_BUILT_PLUGIN_DIR});
        unsetenv("GKDENOISE_ISA");
        return registry;
    };
    static const auto best     = make(nullptr);
    static const auto v3       = make("x86-64-v3");
    static const auto baseline = make("x86-64");
    return variant == Variant::Default    ? *best
           : variant == Variant::CappedV3 ? *v3
                                          : *baseline;
}

/// Interleaved Lab (and optionally gradient) image.
struct LabImage {
    int width = 0, height = 0;
    std::vector<float> lab, gradient;

    LabImage(int w, int h)
        : width(w), height(h), lab(size_t(w) * h * 3, 0.0f),
          gradient(size_t(w) * h * 3, 0.0f)
    {
    }
    float* at(int x, int y) { return &lab[3 * (size_t(y) * width + x)]; }
    const float* at(int x, int y) const { return &lab[3 * (size_t(y) * width + x)]; }
    float* gradient_at(int x, int y) { return &gradient[3 * (size_t(y) * width + x)]; }
    const float* gradient_at(int x, int y) const
    {
        return &gradient[3 * (size_t(y) * width + x)];
    }
};

/// A smooth Lab field plus uniform noise of +-noise, like a noisy render:
/// the range weights are neither all ~1 nor all ~0. One pixel in ten gets a
/// large outlier, the Monte Carlo firefly the filters are meant for.
/// Gradients are random unit vectors, a fifth of them zero (no medium).
inline LabImage noisy_image(int w, int h, unsigned seed, float noise = 8.0f)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    LabImage img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.at(x, y);
            p[0] =
                50.0f + 20.0f * std::sin(0.3f * x) * std::cos(0.2f * y) + noise * u(rng);
            p[1] = 10.0f * std::cos(0.25f * x + 0.1f * y) + noise * u(rng);
            p[2] = -15.0f + 0.5f * y + noise * u(rng);
            if (u(rng) > 0.8f) p[0] += 30.0f * u(rng);
            float* g = img.gradient_at(x, y);
            if (u(rng) < -0.6f) continue;
            float v[3] = {u(rng), u(rng), u(rng)};
            float len  = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + 1e-3f;
            for (int c = 0; c < 3; ++c)
                g[c] = v[c] / len;
        }
    // The host normalises gradients; do it here too so that the naive
    // references see exactly the unit vectors the plugin sees.
    for (size_t i = 0; i < img.gradient.size(); i += 3) {
        double len = std::sqrt(double(img.gradient[i]) * img.gradient[i] +
                               double(img.gradient[i + 1]) * img.gradient[i + 1] +
                               double(img.gradient[i + 2]) * img.gradient[i + 2]);
        for (int c = 0; c < 3 && len > 0; ++c)
            img.gradient[i + c] = float(img.gradient[i + c] / len);
    }
    return img;
}

/// Runs filter `name` with the given parameters; fails the test on error.
inline std::vector<float> run_filter(const std::string& name, const LabImage& img,
                                     const ParamStrings& given,
                                     Variant variant = Variant::Default, int nthreads = 2)
{
    std::string error;
    const FilterPlugin* plugin = built_plugins(variant).find(name, error);
    INFO(error);
    REQUIRE(plugin);
    std::vector<double> params;
    REQUIRE(plugin->resolve_params(given, params, error));
    std::vector<float> out(img.lab.size(), -1.0f);
    REQUIRE(plugin->run(img.width, img.height, img.lab.data(), img.gradient.data(),
                        out.data(), params, nthreads, error));
    return out;
}

/// Runs filter `name` for the pixels of `region` (LayerImages' region) and,
/// if given, only those of them that `used` marks; the rest of the output
/// holds what the host passed (zeros) or whatever the plugin computed
/// beyond the region.
inline std::vector<float> run_filter_in_region(const std::string& name,
                                               const LabImage& img,
                                               const PixelBox& region, int nthreads = 2,
                                               const unsigned char* used = nullptr)
{
    std::string error;
    const FilterPlugin* plugin = built_plugins().find(name, error);
    INFO(error);
    REQUIRE(plugin);
    std::vector<double> params;
    REQUIRE(plugin->resolve_params({}, params, error));
    std::vector<float> out(img.lab.size(), 0.0f);
    LayerImages layers;
    layers.region                  = region;
    layers.used                    = used;
    layers.inputs["indirect_lab"]  = img.lab.data();
    layers.inputs["gradient"]      = img.gradient.data();
    layers.outputs["indirect_lab"] = out.data();
    REQUIRE(plugin->run(img.width, img.height, layers, params, nthreads, error));
    return out;
}

/// Largest absolute difference of two equally sized buffers.
inline double max_abs_difference(const std::vector<float>& a, const std::vector<float>& b)
{
    REQUIRE(a.size() == b.size());
    double worst = 0.0;
    for (size_t i = 0; i < a.size(); ++i)
        worst = std::max(worst, std::abs(double(a[i]) - double(b[i])));
    return worst;
}

} // namespace gk::test
