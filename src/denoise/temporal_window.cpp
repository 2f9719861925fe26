// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "temporal_window.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "common/parallel_chunks.h"

namespace gk {

namespace {

/// Runs `fn(p0, p1)` on ranges of the pixels [0, n) on OIIO's pool, which
/// --threads bounds. Every pixel writes only its own results, so the output
/// does not depend on the thread count.
template <class RangeFn>
void for_pixel_ranges(size_t n, const RangeFn& fn)
{
    parallel_chunks(0, int64_t(n),
                    [&](int64_t p0, int64_t p1) { fn(size_t(p0), size_t(p1)); });
}

template <class PixelFn>
void for_each_pixel(size_t n, const PixelFn& fn)
{
    for_pixel_ranges(n, [&](size_t p0, size_t p1) {
        for (size_t p = p0; p < p1; ++p)
            fn(p);
    });
}

constexpr float kLuminance[3] = {0.2126f, 0.7152f, 0.0722f}; // Rec.709

/// The four pixels around raster position (u, v), pixel centres at i + 0.5,
/// and their bilinear weights; clamped in the outer half pixel.
struct Taps {
    size_t pixel[4];
    float weight[4];
};

bool bilinear_taps(float u, float v, int w, int h, Taps& t)
{
    if (!(u >= 0 && v >= 0 && u <= float(w) && v <= float(h))) return false;
    const float fx = std::clamp(u - 0.5f, 0.0f, float(w - 1));
    const float fy = std::clamp(v - 0.5f, 0.0f, float(h - 1));
    const int x0 = std::min(int(fx), std::max(w - 2, 0)), x1 = std::min(x0 + 1, w - 1);
    const int y0 = std::min(int(fy), std::max(h - 2, 0)), y1 = std::min(y0 + 1, h - 1);
    const float tx = fx - float(x0), ty = fy - float(y0);
    const size_t W = size_t(w);
    t.pixel[0] = size_t(y0) * W + size_t(x0), t.weight[0] = (1 - tx) * (1 - ty);
    t.pixel[1] = size_t(y0) * W + size_t(x1), t.weight[1] = tx * (1 - ty);
    t.pixel[2] = size_t(y1) * W + size_t(x0), t.weight[2] = (1 - tx) * ty;
    t.pixel[3] = size_t(y1) * W + size_t(x1), t.weight[3] = tx * ty;
    return true;
}

/// Channel c of `plane` (nc channels) at the taps; `squared` weights give
/// the variance of the interpolated value from the pixels' variances.
float sample(const std::vector<float>& plane, int nc, int c, const Taps& t,
             bool squared = false)
{
    float v = 0;
    for (int k = 0; k < 4; ++k) {
        const float w = squared ? t.weight[k] * t.weight[k] : t.weight[k];
        v += w * plane[t.pixel[k] * size_t(nc) + size_t(c)];
    }
    return v;
}

/// The luminance of all the light at each pixel (the mean of the halves) and
/// a bound on the variance of that luminance: the channels and the lights
/// come from the same paths and are positively correlated, so their
/// standard deviations are added, not their variances.
void light_luminance(const FrameLayers& f, const std::vector<LightLayers>& lights,
                     size_t n, std::vector<float>& level, std::vector<float>& variance)
{
    struct Planes {
        const std::vector<float>&a, &b, &variance;
    };
    std::vector<Planes> planes;
    for (const LightLayers& l : lights)
        planes.push_back({f.at(l.a), f.at(l.b), f.at(l.variance)});
    level.assign(n, 0);
    variance.resize(n);
    for_each_pixel(n, [&](size_t p) {
        float sigma = 0;
        for (const Planes& l : planes)
            for (int c = 0; c < 3; ++c) {
                level[p] += kLuminance[c] * 0.5f * (l.a[3 * p + c] + l.b[3 * p + c]);
                sigma += kLuminance[c] * std::sqrt(std::max(0.0f, l.variance[3 * p + c]));
            }
        variance[p] = sigma * sigma;
    });
}

/// Relative L1 difference of the summed guides, and the mask difference.
bool guides_match(const FrameLayers& now, const FrameLayers& then, size_t p,
                  const Taps& t, const TemporalSettings& s)
{
    const auto &mask_now = now.at("mask"), &mask_then = then.at("mask");
    if (std::abs(mask_now[p] - sample(mask_then, 1, 0, t)) > s.mask_tolerance)
        return false;
    float difference = 0, level = 0;
    for (const char* guide : {"guide_direct", "guide_indirect"}) {
        const auto &g_now = now.at(guide), &g_then = then.at(guide);
        for (int c = 0; c < 3; ++c) {
            const float a = g_now[3 * p + c], b = sample(g_then, 3, c, t);
            difference += std::abs(a - b);
            level += std::abs(a) + std::abs(b);
        }
    }
    return difference <= s.guide_tolerance * level + 1e-6f;
}

/// Per pixel: the local means of this frame's light and the neighbour's
/// (over pixels where both are valid) agree within the noise.
std::vector<char>
colours_match(const std::vector<float>& level_now, const std::vector<float>& var_now,
              const std::vector<float>& level_then, const std::vector<float>& var_then,
              const std::vector<char>& valid, int w, int h, const TemporalSettings& s)
{
    std::vector<char> ok(valid.size(), 0);
    const int r = s.colour_radius;
    for_each_pixel(valid.size(), [&](size_t p) {
        if (!valid[p]) return;
        const int x = int(p % size_t(w)), y = int(p / size_t(w));
        double now = 0, then = 0, var = 0;
        int count = 0;
        for (int dy = std::max(0, y - r); dy <= std::min(h - 1, y + r); ++dy)
            for (int dx = std::max(0, x - r); dx <= std::min(w - 1, x + r); ++dx) {
                const size_t q = size_t(dy) * size_t(w) + size_t(dx);
                if (!valid[q]) continue;
                now += level_now[q], then += level_then[q];
                var += var_now[q] + var_then[q];
                ++count;
            }
        // The variance of a difference of two means of `count` pixels.
        const double d = (now - then) / count, se2 = var / (double(count) * count);
        const double allowed = s.colour_sigmas * std::sqrt(se2) +
                               s.relative_tolerance * std::abs(now / count);
        ok[p] = std::abs(d) <= allowed;
    });
    return ok;
}

/// Running sums of the kept samples of each light.
struct WindowSums {
    std::vector<std::vector<float>> a, b, variance;
    std::vector<float> weight;
};

/// Reprojects the frames of one side of the window (nearest first) step by
/// step along `motion` ("motion_prev" or "motion_next") and adds the samples
/// that pass both tests to `sums`.
void add_side(const FrameLayers& current, const std::vector<const FrameLayers*>& side,
              const char* motion, int w, int h, const std::vector<LightLayers>& lights,
              const TemporalSettings& s, WindowSums& sums, TemporalReport& report)
{
    const size_t n = size_t(w) * size_t(h);
    std::vector<float> u(n), v(n);
    std::vector<char> valid(n, 1);
    for (size_t p = 0; p < n; ++p)
        u[p] = float(p % size_t(w)) + 0.5f, v[p] = float(p / size_t(w)) + 0.5f;
    std::vector<float> level_now, var_now;
    light_luminance(current, lights, n, level_now, var_now);
    const FrameLayers* from = &current;
    for (const FrameLayers* frame : side) {
        // One step: where each pixel's point is in `frame`, by `from`'s motion.
        const std::vector<float>& step = from->at(motion);
        for_each_pixel(n, [&](size_t p) {
            Taps t;
            if (valid[p] && bilinear_taps(u[p], v[p], w, h, t)) {
                u[p] += sample(step, 2, 0, t);
                v[p] += sample(step, 2, 1, t);
                valid[p] = bilinear_taps(u[p], v[p], w, h, t);
            } else {
                valid[p] = 0;
            }
        });
        std::vector<float> level_then(n, 0), var_then(n, 0), level_full, var_full;
        light_luminance(*frame, lights, n, level_full, var_full);
        // Plain weights for the variance too: neighbouring interpolated
        // pixels share taps, so for a box mean that is the safer bound.
        for_each_pixel(n, [&](size_t p) {
            Taps t;
            if (valid[p] && bilinear_taps(u[p], v[p], w, h, t)) {
                level_then[p] = sample(level_full, 1, 0, t);
                var_then[p]   = sample(var_full, 1, 0, t);
            }
        });
        const std::vector<char> colour_ok =
            colours_match(level_now, var_now, level_then, var_then, valid, w, h, s);
        std::atomic<long long> offered{0}, kept{0};
        for_pixel_ranges(n, [&](size_t p0, size_t p1) {
            long long range_offered = 0, range_kept = 0;
            for (size_t p = p0; p < p1; ++p) {
                if (!valid[p]) continue;
                ++range_offered;
                Taps t;
                bilinear_taps(u[p], v[p], w, h, t);
                if (!colour_ok[p] || !guides_match(current, *frame, p, t, s)) {
                    // What this frame shows there is something else: its
                    // motion would lead the chain onto another surface.
                    valid[p] = 0;
                    continue;
                }
                ++range_kept;
                sums.weight[p] += 1;
                for (size_t l = 0; l < lights.size(); ++l)
                    for (int c = 0; c < 3; ++c) {
                        sums.a[l][3 * p + c] += sample(frame->at(lights[l].a), 3, c, t);
                        sums.b[l][3 * p + c] += sample(frame->at(lights[l].b), 3, c, t);
                        sums.variance[l][3 * p + c] +=
                            sample(frame->at(lights[l].variance), 3, c, t, true);
                    }
            }
            offered += range_offered;
            kept += range_kept;
        });
        report.samples_offered += offered;
        report.samples_kept += kept;
        from = frame;
    }
}

} // namespace

std::vector<LightLayers> half_buffer_lights(const std::vector<std::string>& lights)
{
    std::vector<LightLayers> out;
    for (const std::string& l : lights)
        out.push_back({l + "_a", l + "_b", l + "_variance"});
    return out;
}

const std::vector<std::string>& temporal_guide_layers()
{
    static const std::vector<std::string> layers = {"motion_prev", "motion_next", "mask",
                                                    "guide_direct", "guide_indirect"};
    return layers;
}

TemporalReport average_window(FrameLayers& current,
                              const std::vector<const FrameLayers*>& earlier,
                              const std::vector<const FrameLayers*>& later, int width,
                              int height, const std::vector<LightLayers>& lights,
                              const TemporalSettings& settings)
{
    TemporalReport report;
    if (earlier.empty() && later.empty()) return report;
    const size_t n = size_t(width) * size_t(height);
    WindowSums sums;
    sums.weight.assign(n, 1); // the current frame's own sample
    for (const LightLayers& l : lights) {
        sums.a.push_back(current.at(l.a));
        sums.b.push_back(current.at(l.b));
        sums.variance.push_back(current.at(l.variance));
    }
    add_side(current, earlier, "motion_prev", width, height, lights, settings, sums,
             report);
    add_side(current, later, "motion_next", width, height, lights, settings, sums,
             report);
    // Means of the kept samples; the variance of a mean of k independent
    // samples is the sum of their variances over k^2.
    for (size_t l = 0; l < lights.size(); ++l) {
        std::vector<float>&a = current.at(lights[l].a), &b = current.at(lights[l].b),
        &var = current.at(lights[l].variance);
        for_each_pixel(n, [&](size_t p) {
            for (int c = 0; c < 3; ++c) {
                const float k  = sums.weight[p];
                a[3 * p + c]   = sums.a[l][3 * p + c] / k;
                b[3 * p + c]   = sums.b[l][3 * p + c] / k;
                var[3 * p + c] = sums.variance[l][3 * p + c] / (k * k);
            }
        });
    }
    return report;
}

} // namespace gk
