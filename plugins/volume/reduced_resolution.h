// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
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
/// M^2 is capped here, so that no weight underflows: a pixel this far from
/// every fit's data (or whose M^2 is NaN) gets the fits' plain bilinear mean.
constexpr float kMaxM2 = 1e30f;

namespace detail {

/// min(m2, kMaxM2), and kMaxM2 where m2 is NaN, for one value as for a
/// vector (whose min returns its second operand where either is NaN).
inline float capped_m2(float m2)
{
    return m2 < kMaxM2 ? m2 : kMaxM2;
}
inline vfloat capped_m2(const vfloat& m2)
{
    return OIIO::simd::min(m2, vfloat(kMaxM2));
}

/// One channel's local models at every reduced pixel P, planar, as a
/// prediction reads them: with d_j = g_j - guide_j(P), y = intercept +
/// sum_j slope_j d_j and M^2 = sum_j (d_j - mean_j)^2 inverse_spread_j.
struct ChannelModels {
    const float* intercept         = nullptr;
    const float *slope[kMaxGuides] = {}, *mean[kMaxGuides] = {};
    std::vector<float> guide[kMaxGuides], inverse_spread[kMaxGuides];
};

/// The reduced rows around one full-resolution row, as offsets of their
/// first pixels, and their bilinear weights.
struct RowTaps {
    size_t rows[2];
    float weight[2];
};

/// The estimate at a pixel (lanes of pixels for a vector) whose guides are g,
/// from the models at columns left and right (lanes left + i, right + i) of
/// the two reduced rows: the predictions averaged with the bilinear weights,
/// left_weight and 1 - left_weight across, each over 1 + M^2.
template <int G, class V>
inline V predict(const ChannelModels& m, const RowTaps& taps, const V* g, size_t left,
                 size_t right, float left_weight)
{
    V sum(0.0f), total(0.0f);
    auto add = [&](size_t p, float bilinear) {
        V prediction = load_lanes<V>(m.intercept + p), m2(0.0f);
        for (int j = 0; j < G; ++j) {
            const V d   = g[j] - load_lanes<V>(m.guide[j].data() + p);
            const V off = d - load_lanes<V>(m.mean[j] + p);
            prediction += load_lanes<V>(m.slope[j] + p) * d;
            m2 += off * off * load_lanes<V>(m.inverse_spread[j].data() + p);
        }
        const V weight = V(bilinear) / (V(1.0f) + capped_m2(m2));
        sum += weight * prediction;
        total += weight;
    };
    for (int r = 0; r < 2; ++r) {
        add(taps.rows[r] + left, taps.weight[r] * left_weight);
        add(taps.rows[r] + right, taps.weight[r] * (1 - left_weight));
    }
    return sum / total;
}

/// Row y of one channel's estimates into `out`. The pixels 2k + 1 and 2k + 2
/// lie between the reduced columns k and k + 1, at 1/4 and 3/4 of the way
/// (Taps), so a vector of such pairs reads the models of consecutive reduced
/// columns. The row's guides are split into its odd and even pixels for it.
template <int G>
void predict_row(const ChannelModels& m, const std::vector<InterleavedRGB>& guides, int c,
                 int y, int width, int rw, int rh, float* out)
{
    const Taps row(y, rh);
    const RowTaps taps{{size_t(row.i0) * size_t(rw), size_t(row.i1) * size_t(rw)},
                       {1 - row.t, row.t}};
    // odd[j][k], even[j][k]: guide j at pixels 2k + 1 and 2k, and their estimates.
    // Pair rw - 1 reads and writes one place past the row's pixels (its even
    // one, 2 rw, is not in the image, nor its odd one if the width is odd).
    const size_t half = size_t(rw) + 1;
    std::vector<float> odd(G * half, 0.0f), even(G * half, 0.0f);
    std::vector<float> odd_out(half), even_out(half);
    const size_t first = size_t(y) * size_t(width);
    for (int j = 0; j < G; ++j)
        for (int x = 0; x < width; ++x)
            (x % 2 ? odd : even)[size_t(j) * half + size_t(x / 2)] =
                guides[size_t(j)].at(first + size_t(x), c);
    // Pixel 0 lies at reduced column 0 (the pair before the first has no other).
    float g[kMaxGuides];
    for (int j = 0; j < G; ++j)
        g[j] = even[size_t(j) * half];
    even_out[0] = predict<G>(m, taps, g, 0, 0, 0.25f);
    // Pair k >= 0: lanes k, k + 1, ... for a vector.
    auto pair = [&](auto lanes, int k) {
        using V = decltype(lanes);
        V g_odd[kMaxGuides], g_even[kMaxGuides];
        for (int j = 0; j < G; ++j) {
            g_odd[j]  = load_lanes<V>(&odd[size_t(j) * half + size_t(k)]);
            g_even[j] = load_lanes<V>(&even[size_t(j) * half + size_t(k + 1)]);
        }
        // Clamped to the image: at its end both taps are the same column.
        const size_t left = size_t(k), right = size_t(std::min(k + 1, rw - 1));
        store_lanes(predict<G>(m, taps, g_odd, left, right, 0.75f), &odd_out[size_t(k)]);
        store_lanes(predict<G>(m, taps, g_even, left, right, 0.25f),
                    &even_out[size_t(k + 1)]);
    };
    // Vectors for the pairs 0 .. rw - 2, which lie inside the reduced row.
    int k = 0;
    for (; k + kLanes <= rw - 1; k += kLanes)
        pair(vfloat(), k);
    for (; k <= rw - 1; ++k)
        pair(0.0f, k);
    for (int x = 0; x < width; ++x)
        out[first + size_t(x)] = x % 2 ? odd_out[size_t(x / 2)] : even_out[size_t(x / 2)];
}

} // namespace detail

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
    const size_t guide_count = fits.slope.size(), n = size_t(rw) * size_t(rh);
    assert(guide_count <= size_t(detail::kMaxGuides) && guides.size() == guide_count);
    detail::ChannelModels models[3];
    for (int c = 0; c < 3; ++c) {
        detail::ChannelModels& m = models[c];
        m.intercept              = fits.intercept.c[c].data();
        for (size_t j = 0; j < guide_count; ++j) {
            m.slope[j] = fits.slope[j].c[c].data();
            m.mean[j]  = fits.offset_mean[j].c[c].data();
            m.guide[j].resize(n);
            m.inverse_spread[j].resize(n);
        }
    }
    for_each_row(rh, nthreads, [&](int ry) {
        for (size_t p = size_t(ry) * size_t(rw); p < size_t(ry + 1) * size_t(rw); ++p)
            for (int c = 0; c < 3; ++c)
                for (size_t j = 0; j < guide_count; ++j) {
                    const double gp     = reduced_guides[j].at(p, c);
                    const double mean   = fits.offset_mean[j].c[c][p],
                                 square = fits.offset_square[j].c[c][p];
                    const double spread = std::max(0.0, square - mean * mean) +
                                          kRelativeSpreadFloor * (gp * gp + square) +
                                          kSpreadFloor;
                    models[c].guide[j][p]          = float(gp);
                    models[c].inverse_spread[j][p] = float(1 / spread);
                }
    });
    Planes3 out(width, height, 0);
    for_each_row(height, nthreads, [&](int y) {
        for (int c = 0; c < 3; ++c) {
            float* plane = out.c[c].data();
            switch (guide_count) {
            case 0:
                detail::predict_row<0>(models[c], guides, c, y, width, rw, rh, plane);
                break;
            case 1:
                detail::predict_row<1>(models[c], guides, c, y, width, rw, rh, plane);
                break;
            case 2:
                detail::predict_row<2>(models[c], guides, c, y, width, rw, rh, plane);
                break;
            default:
                detail::predict_row<3>(models[c], guides, c, y, width, rw, rh, plane);
                break;
            }
        }
    });
    return out;
}

} // namespace gkf
