// The volume filter's fit at half resolution (its `scale=2`, the default
// from 256x256 up). The layers are averaged over 2x2 pixels, the regression
// of cross_regression.h runs on that image with windows of half the radius,
// and the local linear models it fits there predict each full-resolution
// pixel from its own guides, as the fast guided filter applies its coarse
// models to the fine guide (K. He and J. Sun, Fast guided filter, arXiv
// 1505.00996, 2015). The guides are noise-free, so the detail they carry
// comes back at full resolution; what the fit adds, an offset and a slope
// per guide, varies slowly. A quarter of the pixels with a quarter of the
// offsets: 1/16 of the fit's work.
#pragma once

#include <algorithm>
#include <cassert>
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

/// The local fits of a reduced image, per pixel P and channel: the model
/// y = intercept + sum_j slope[j] (g_j - g_j(P)), and where it has its data:
/// the weighted mean and mean square of g_j(q) - g_j(P) over its window.
struct LocalFits {
    Planes3 intercept;
    std::vector<Planes3> slope, offset_mean, offset_square;
};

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

/// The least spread of a fit's data along a guide: a standard deviation of
/// 1 % of the guide's level there (its value at P and the data's RMS offset
/// from it; more than float's rounding of mean square - mean^2), and 1e-6.
constexpr double kRelativeSpreadFloor = 1e-4, kSpreadFloor = 1e-12;

/// The estimate at each pixel of a width x height image from the fits of its
/// 2x2 reduction (`reduced_guides` there): each of the four reduced pixels P
/// around the pixel's centre predicts its value from the pixel's own guides,
/// and the predictions are averaged with the bilinear weights, each divided
/// by 1 + M^2, M^2 = sum_j (d_j - mean_j)^2 / variance_j, d_j = g_j - g_j(P)
/// and mean_j, variance_j those of the regressor in P's fit. That is the
/// fit's own prediction variance (its leverage) up to a factor, with the
/// guides taken as uncorrelated: a fit whose data all lie near one guide
/// value (next to a noiseless background, where NL-means weighs few pixels)
/// has steep, unfounded slopes, and the pixels it would extrapolate to get
/// their estimates from the other fits. Planar RGB.
inline Planes3 apply_local_fits(const LocalFits& fits,
                                const std::vector<InterleavedRGB>& reduced_guides,
                                const std::vector<InterleavedRGB>& guides, int width,
                                int height, int nthreads)
{
    const int rw = fits.intercept.width, rh = fits.intercept.height;
    const size_t guide_count = fits.slope.size();
    assert(guide_count <= size_t(detail::kMaxGuides));
    // Per reduced pixel P and channel, what its prediction at a pixel needs,
    // in one place: with d_j = g_j - g_j(P), y = intercept + sum_j slope_j d_j
    // and M^2 = sum_j (d_j - mean_j)^2 / spread_j.
    struct Model {
        float intercept;
        float slope[detail::kMaxGuides], guide[detail::kMaxGuides],
            mean[detail::kMaxGuides], inverse_spread[detail::kMaxGuides];
    };
    std::vector<Model> models(size_t(rw) * size_t(rh) * 3);
    for_each_row(rh, nthreads, [&](int ry) {
        for (size_t p = size_t(ry) * size_t(rw); p < size_t(ry + 1) * size_t(rw); ++p)
            for (int c = 0; c < 3; ++c) {
                Model& m    = models[3 * p + size_t(c)];
                m.intercept = fits.intercept.c[c][p];
                for (size_t j = 0; j < guide_count; ++j) {
                    const double gp     = reduced_guides[j].at(p, c);
                    const double mean   = fits.offset_mean[j].c[c][p],
                                 square = fits.offset_square[j].c[c][p];
                    const double spread = std::max(0.0, square - mean * mean) +
                                          kRelativeSpreadFloor * (gp * gp + square) +
                                          kSpreadFloor;
                    m.slope[j]          = fits.slope[j].c[c][p];
                    m.guide[j]          = float(gp);
                    m.mean[j]           = float(mean);
                    m.inverse_spread[j] = float(1 / spread);
                }
            }
    });
    Planes3 out(width, height, 0);
    std::vector<Taps> columns;
    for (int x = 0; x < width; ++x)
        columns.emplace_back(x, rw);
    for_each_row(height, nthreads, [&](int y) {
        const Taps row(y, rh);
        for (int x = 0; x < width; ++x) {
            const Taps& col         = columns[size_t(x)];
            const size_t pixel      = size_t(y) * size_t(width) + size_t(x);
            const size_t taps[4]    = {size_t(row.i0) * size_t(rw) + size_t(col.i0),
                                       size_t(row.i0) * size_t(rw) + size_t(col.i1),
                                       size_t(row.i1) * size_t(rw) + size_t(col.i0),
                                       size_t(row.i1) * size_t(rw) + size_t(col.i1)};
            const float bilinear[4] = {(1 - row.t) * (1 - col.t), (1 - row.t) * col.t,
                                       row.t * (1 - col.t), row.t * col.t};
            for (int c = 0; c < 3; ++c) {
                float g[detail::kMaxGuides];
                for (size_t j = 0; j < guide_count; ++j)
                    g[j] = guides[j].at(pixel, c);
                double sum = 0, total = 0, plain = 0;
                for (int k = 0; k < 4; ++k) {
                    const Model& m   = models[3 * taps[k] + size_t(c)];
                    float prediction = m.intercept, m2 = 0;
                    for (size_t j = 0; j < guide_count; ++j) {
                        const float d = g[j] - m.guide[j], off = d - m.mean[j];
                        prediction += m.slope[j] * d;
                        m2 += off * off * m.inverse_spread[j];
                    }
                    const double weight = bilinear[k] / (1.0 + double(m2));
                    sum += weight * prediction;
                    total += weight;
                    plain += double(bilinear[k]) * prediction;
                }
                // Every weight is 0 only where m2 overflows for all four: guides
                // some 1e13 from every fit's data.
                out.c[c][pixel] = float(total > 0 ? sum / total : plain);
            }
        }
    });
    return out;
}

} // namespace gkf
