// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/input_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <OpenImageIO/strutil.h>

#include "common/parallel_chunks.h"

namespace gk {

using OIIO::Strutil::fmt::format;

namespace {

// The colour and its parts come from the same samples, so they agree to
// storage precision; half floats round to 1 part in 2048.
constexpr float kRelativeTolerance = 2e-3f;
// Share of the colour by which direct + indirect may miss it (1 %), and
// share of the pixels where a part may exceed it, before a warning.
constexpr double kSplitMismatch   = 0.01;
constexpr double kExceedingPixels = 0.01;

std::string percent(double fraction)
{
    return format("{:.1f}%", 100.0 * fraction);
}

std::string rgb(const float* v)
{
    return format("({:.4g}, {:.4g}, {:.4g})", v[0], v[1], v[2]);
}

// The share of pixels where `part` is brighter than `color` in a channel, and
// the first such pixel.
/// Reduces pixels [0, n) in fixed blocks: `partial(i0, i1)` for each block
/// in parallel, then `combine(total, block_result)` in block order, so the
/// result is the same on any number of threads. (Serial, the checks of a 2K
/// frame's light layers took 30 ms.)
template <class Partial, class Combine>
auto reduce_pixels(size_t n, const Partial& partial, const Combine& combine)
{
    constexpr size_t kBlock = 1 << 16;
    using Result            = decltype(partial(size_t(0), size_t(0)));
    std::vector<Result> blocks((n + kBlock - 1) / kBlock);
    parallel_each(0, int64_t(blocks.size()), [&](int64_t b) {
        blocks[b] = partial(size_t(b) * kBlock, std::min(n, size_t(b + 1) * kBlock));
    });
    Result total{};
    for (const Result& block : blocks)
        combine(total, block);
    return total;
}

double exceeding_share(const std::vector<float>& color, const std::vector<float>& part,
                       size_t& first)
{
    struct Exceeding {
        size_t count = 0, first = SIZE_MAX;
    };
    const size_t n       = color.size() / 3;
    const Exceeding seen = reduce_pixels(
        n,
        [&](size_t i0, size_t i1) {
            Exceeding e;
            for (size_t i = i0; i < i1; ++i)
                for (int c = 0; c < 3; ++c) {
                    const float v = color[3 * i + c];
                    if (part[3 * i + c] > v + kRelativeTolerance * std::abs(v) + 1e-6f) {
                        e.first = std::min(e.first, i);
                        ++e.count;
                        break;
                    }
                }
            return e;
        },
        [](Exceeding& total, const Exceeding& block) {
            total.count += block.count;
            total.first = std::min(total.first, block.first);
        });
    first = std::min(seen.first, n);
    return n ? double(seen.count) / double(n) : 0.0;
}

/// How far colour - direct - indirect is from 0, summed, against the colour.
struct SplitMismatch {
    double missing = 0, total = 0, worst = -1;
    size_t worst_at = 0;
};

SplitMismatch split_mismatch(const std::vector<float>& color,
                             const std::vector<float>& direct,
                             const std::vector<float>& indirect)
{
    return reduce_pixels(
        color.size() / 3,
        [&](size_t i0, size_t i1) {
            SplitMismatch m;
            for (size_t i = i0; i < i1; ++i) {
                double pixel = 0;
                for (int c = 0; c < 3; ++c) {
                    const size_t k = 3 * i + c;
                    pixel += std::abs(double(color[k]) - direct[k] - indirect[k]);
                    m.total += std::abs(double(color[k]));
                }
                m.missing += pixel;
                if (pixel > m.worst) {
                    m.worst    = pixel;
                    m.worst_at = i;
                }
            }
            return m;
        },
        [](SplitMismatch& all, const SplitMismatch& block) {
            all.missing += block.missing;
            all.total += block.total;
            if (block.worst > all.worst) { // the first of equal ones, as serially
                all.worst    = block.worst;
                all.worst_at = block.worst_at;
            }
        });
}

/// How far the remainder (colour - direct - indirect) is from the
/// background, against the colour: the signed residual summed over blocks
/// of kBlock x kBlock pixels, so that its noise averages out, and the
/// blocks' absolute sums added.
constexpr int kRemainderBlock          = 8;
constexpr double kUnexplainedRemainder = 0.05;

SplitMismatch unexplained_remainder(const std::vector<float>& color,
                                    const std::vector<float>& direct,
                                    const std::vector<float>& indirect,
                                    const std::vector<float>& background, int width)
{
    const size_t n      = color.size() / 3;
    const int height    = int(n / size_t(width));
    const int block_row = kRemainderBlock;
    std::vector<SplitMismatch> rows(size_t((height + block_row - 1) / block_row));
    parallel_each(0, int64_t(rows.size()), [&](int64_t r) {
        SplitMismatch& m = rows[size_t(r)];
        const int y0 = int(r) * block_row, y1 = std::min(height, y0 + block_row);
        for (int x0 = 0; x0 < width; x0 += kRemainderBlock) {
            double residual[3] = {0, 0, 0}, block = 0;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < std::min(width, x0 + kRemainderBlock); ++x)
                    for (int c = 0; c < 3; ++c) {
                        const size_t k = 3 * (size_t(y) * size_t(width) + size_t(x)) + c;
                        residual[c] +=
                            double(color[k]) - direct[k] - indirect[k] - background[k];
                        m.total += std::abs(double(color[k]));
                    }
            for (double v : residual)
                block += std::abs(v);
            m.missing += block;
            if (block > m.worst) {
                m.worst    = block;
                m.worst_at = size_t(y0) * size_t(width) + size_t(x0);
            }
        }
    });
    SplitMismatch all;
    for (const SplitMismatch& row : rows) {
        all.missing += row.missing;
        all.total += row.total;
        if (row.worst > all.worst) {
            all.worst    = row.worst;
            all.worst_at = row.worst_at;
        }
    }
    return all;
}

} // namespace

std::string
check_light_split(const std::vector<float>& color, const std::vector<float>* direct,
                  const std::vector<float>& indirect, const std::string& direct_layer,
                  const std::string& indirect_layer, const CheckedRegion& region,
                  const std::vector<float>* background, bool remainder)
{
    auto where = [&](size_t i) {
        return format("x={}, y={}", region.x0 + int(i % size_t(region.width)),
                      region.y0 + int(i / size_t(region.width)));
    };
    size_t first      = 0;
    const double over = exceeding_share(color, indirect, first);
    if (over > kExceedingPixels)
        return format("layer '{}' (indirect=) is brighter than the colour in {} of the "
                      "pixels (first at {}: {} against {}): it is not a part of the "
                      "colour; pass indirect= naming the indirect (multiple-scattering) "
                      "light of the same render",
                      indirect_layer, percent(over), where(first),
                      rgb(&indirect[3 * first]), rgb(&color[3 * first]));
    if (!direct) return "";
    if (remainder) {
        if (!background) return ""; // expected, and nothing to tell it by
        const auto [missing, total, worst, worst_at] =
            unexplained_remainder(color, *direct, indirect, *background, region.width);
        if (total <= 0 || missing <= kUnexplainedRemainder * total) return "";
        return format("{} of the colour is neither in layers '{}' and '{}' nor the "
                      "background seen through the medium (guide_transmitted; most in "
                      "the 8x8 pixels from {}): surfaces, emission or another medium "
                      "the guides do not describe. It is denoised with the rest of the "
                      "remainder, on that guide",
                      percent(missing / total), direct_layer, indirect_layer,
                      where(worst_at));
    }
    const auto [missing, total, worst, worst_at] =
        split_mismatch(color, *direct, indirect);
    if (total <= 0 || missing <= kSplitMismatch * total) return "";
    const float* c = &color[3 * worst_at];
    float sum[3];
    for (int k = 0; k < 3; ++k)
        sum[k] = (*direct)[3 * worst_at + k] + indirect[3 * worst_at + k];
    return format("the colour is not direct + indirect: layers '{}' and '{}' miss {} of "
                  "it (most at {}: colour {}, direct + indirect {}); the direct layer "
                  "does not hold all the other light (Cycles' VolumeDir, for one, has no "
                  "background or surfaces). The beauty is rebuilt as colour - light + "
                  "filtered light, so the rest is kept",
                  direct_layer, indirect_layer, percent(missing / total), where(worst_at),
                  rgb(c), rgb(sum));
}

std::string check_mask(const std::vector<float>& mask, const std::string& mask_layer,
                       bool may_be_constant)
{
    if (mask.empty()) return "";
    float lo = mask[0], hi = mask[0];
    size_t nonfinite = 0;
    for (float m : mask) {
        if (!std::isfinite(m)) {
            ++nonfinite;
            continue;
        }
        lo = std::min(lo, m);
        hi = std::max(hi, m);
    }
    if (nonfinite)
        return format("mask '{}' has {} non-finite value(s), read as 0 (outside the "
                      "medium)",
                      mask_layer, nonfinite);
    if (lo < -1e-6f || hi > 1.0f + 1e-6f)
        return format("mask '{}' has values outside [0, 1] (from {:.4g} to {:.4g}), "
                      "clamped: a coverage mask is a fraction of the pixel (depth or "
                      "mist are not)",
                      mask_layer, lo, hi);
    if (hi - lo < 1e-6f && !may_be_constant)
        return format("mask '{}' is {:.4g} over the whole image, so every pixel is "
                      "filtered alike; if the medium does not {} the frame, it is not a "
                      "coverage mask (pass mask= naming one, e.g. the alpha of a "
                      "transparent render)",
                      mask_layer, lo, lo >= 0.5f ? "fill" : "miss");
    return "";
}

std::string check_gradient(const std::vector<float>& gradient,
                           const std::vector<float>& mask,
                           const std::vector<std::string>& channel_names,
                           const std::string& gradient_layer)
{
    std::vector<std::string> suffixes;
    for (const std::string& name : channel_names)
        suffixes.push_back(name.substr(name.rfind('.') + 1));
    if (suffixes == std::vector<std::string>{"R", "G", "B"})
        return format("layer '{}' (gradient=) has colour channels R, G, B: the density "
                      "gradient is data (X, Y, Z), never a colour pass",
                      gradient_layer);
    size_t covered = 0, bad = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
        if (!(mask[i] > 0.5f)) continue;
        ++covered;
        const float* g     = &gradient[3 * i];
        const float length = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        if (length != 0.0f && !(std::abs(length - 1.0f) <= 0.05f)) ++bad;
    }
    if (covered && double(bad) > 0.05 * double(covered))
        return format("gradient '{}' is not unit length in {} of the pixels inside the "
                      "mask: gkrender writes the unit direction of the density "
                      "gradient; other layers are normalised before filtering",
                      gradient_layer, percent(double(bad) / double(covered)));
    return "";
}

} // namespace gk
