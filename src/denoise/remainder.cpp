// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/remainder.h"

#include "common/parallel_chunks.h"
#include "denoise/half_buffers.h"

namespace gk {

namespace {

/// total - first - second, per value.
std::vector<float> difference(const std::vector<float>& total,
                              const std::vector<float>& first,
                              const std::vector<float>& second)
{
    std::vector<float> out(total.size());
    parallel_each(0, int64_t(total.size()), [&](int64_t i) {
        out[size_t(i)] = total[size_t(i)] - first[size_t(i)] - second[size_t(i)];
    });
    return out;
}

} // namespace

std::vector<std::string> colour_half_layers()
{
    return {"beauty_a", "beauty_b"};
}

void add_remainder(LightPlanes& layers, const std::vector<float>& color, int width,
                   int height)
{
    layers["remainder"] = difference(color, layers.at("direct"), layers.at("indirect"));
    const bool halves   = layers.count("beauty_a") && layers.count("beauty_b") &&
                        layers.count("direct_a") && layers.count("direct_b") &&
                        layers.count("indirect_a") && layers.count("indirect_b");
    if (halves) {
        std::vector<float> a = difference(layers.at("beauty_a"), layers.at("direct_a"),
                                          layers.at("indirect_a"));
        std::vector<float> b = difference(layers.at("beauty_b"), layers.at("direct_b"),
                                          layers.at("indirect_b"));
        layers["remainder_variance"] =
            variance_of_mean(a, b, width, height, kHalvesVarianceRadius);
        layers["remainder_a"] = std::move(a);
        layers["remainder_b"] = std::move(b);
    }
    for (const std::string& name : colour_half_layers())
        layers.erase(name);
}

} // namespace gk
