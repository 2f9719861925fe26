// The volume filter's fit at half resolution (its `scale=2`, the default).
// The layers are averaged over 2x2 pixels, the regression of
// cross_regression.h runs on that image with windows of half the radius, and
// the local linear model it fits there is applied at full resolution to the
// full-resolution guides, as the fast guided filter does (K. He and J. Sun,
// Fast guided filter, arXiv 1505.00996, 2015). The guides are noise-free, so
// the detail they carry comes back at full resolution; what the fit adds, an
// offset and a slope per guide, varies slowly and interpolates well. A
// quarter of the pixels with a quarter of the offsets: 1/16 of the work.
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

#include "common/window_filter.h"
#include "cross_regression.h"

namespace gkf {

/// An interleaved RGB image held here.
struct RGBImage {
    int width = 0, height = 0;
    std::vector<float> pixels;
    InterleavedRGB view() const { return {pixels.data()}; }
};

/// The 2x2 means of a width x height image: (width + 1) / 2 x (height + 1) / 2
/// pixels, those of an odd last column or row the means of the pixels there
/// are. With `of_variance`, `in` holds the variances of pixel means and the
/// result is the variance of their mean (their sum over n^2).
inline RGBImage reduce_2x2(const InterleavedRGB& in, int width, int height,
                           bool of_variance)
{
    RGBImage out{(width + 1) / 2, (height + 1) / 2, {}};
    out.pixels.assign(size_t(out.width) * size_t(out.height) * 3, 0.0f);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            const int x1 = std::min(width, 2 * x + 2), y1 = std::min(height, 2 * y + 2);
            const float n = float((x1 - 2 * x) * (y1 - 2 * y));
            float* mean   = &out.pixels[3 * (size_t(y) * size_t(out.width) + size_t(x))];
            for (int yy = 2 * y; yy < y1; ++yy)
                for (int xx = 2 * x; xx < x1; ++xx)
                    for (int c = 0; c < 3; ++c)
                        mean[c] += in.at(size_t(yy) * size_t(width) + size_t(xx), c);
            for (int c = 0; c < 3; ++c)
                mean[c] /= of_variance ? n * n : n;
        }
    return out;
}

/// A local linear model per pixel and channel of a reduced image:
/// y = offset + sum_j slope[j] g_j, g_j the same channel of guide j.
struct LinearModel {
    Planes3 offset;
    std::vector<Planes3> slope;
};

/// The model of a fit centred at each pixel P, y = b0 + sum_j b_j (g_j - g_j(P)),
/// made independent of P: offset = b0 - sum_j b_j g_j(P).
inline LinearModel model_of_fit(Planes3 intercept, std::vector<Planes3> slope,
                                const std::vector<InterleavedRGB>& guides)
{
    LinearModel model{std::move(intercept), std::move(slope)};
    const size_t n = size_t(model.offset.width) * size_t(model.offset.height);
    for (size_t j = 0; j < model.slope.size(); ++j)
        for (int c = 0; c < 3; ++c)
            for (size_t i = 0; i < n; ++i)
                model.offset.c[c][i] -= model.slope[j].c[c][i] * guides[j].at(i, c);
    return model;
}

/// Bilinear taps along one axis: full-resolution pixel x, whose centre x + 1/2
/// is at (x + 1/2) / 2 - 1/2 in reduced pixels, between reduced pixels i0
/// and i1 = i0 + 1 with weight t on i1; clamped to the `reduced` pixels.
struct Taps {
    int i0, i1;
    float t;
    Taps(int x, int reduced)
    {
        const float at = std::max(0.0f, (float(x) + 0.5f) * 0.5f - 0.5f);
        i0             = std::min(int(at), reduced - 1);
        i1             = std::min(i0 + 1, reduced - 1);
        t              = at - float(int(at));
    }
};

/// Evaluates `model`, fitted on the 2x2 reduction of a width x height image,
/// at each of that image's pixels: its coefficients interpolated bilinearly
/// between the reduced pixels' centres, applied to that pixel's own guides.
/// `out` is interleaved RGB.
inline void apply_linear_model(const LinearModel& model,
                               const std::vector<InterleavedRGB>& guides, int width,
                               int height, int nthreads, float* out)
{
    const int rw = model.offset.width, rh = model.offset.height;
    std::vector<Taps> columns;
    for (int x = 0; x < width; ++x)
        columns.emplace_back(x, rw);
    for_each_row(height, nthreads, [&](int y) {
        const Taps row(y, rh);
        auto sample = [&](const Planes3& plane, int c, const Taps& col) {
            const Plane& p = plane.c[c];
            auto at        = [&](int yy, int xx) {
                return p[size_t(yy) * size_t(rw) + size_t(xx)];
            };
            const float top =
                at(row.i0, col.i0) + col.t * (at(row.i0, col.i1) - at(row.i0, col.i0));
            const float bottom =
                at(row.i1, col.i0) + col.t * (at(row.i1, col.i1) - at(row.i1, col.i0));
            return top + row.t * (bottom - top);
        };
        for (int x = 0; x < width; ++x) {
            const size_t pixel = size_t(y) * size_t(width) + size_t(x);
            for (int c = 0; c < 3; ++c) {
                float value = sample(model.offset, c, columns[size_t(x)]);
                for (size_t j = 0; j < model.slope.size(); ++j)
                    value += sample(model.slope[j], c, columns[size_t(x)]) *
                             guides[j].at(pixel, c);
                out[3 * pixel + size_t(c)] = value;
            }
        }
    });
}

} // namespace gkf
