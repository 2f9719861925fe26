// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The core of the `volume` filter: NL-means weights from one half buffer,
// variance-normalised (Rousselle et al. 2012), and a weighted first-order
// regression of the other half buffer on noise-free guides (NFOR, Bitterli et
// al. 2016), evaluated at the window's centre.
//
// Per pixel p and window offset d, q = p + d:
//   dist(p, q) = mean over channels and over the (2f+1)^2 patch of
//       ((u(p) - u(q))^2 - (v(p) + min(v(p), v(q)))) / (eps + k^2 (v(p) + v(q)))
//   w(p, q) = exp(-max(0, dist)),
// u the weighting buffer and v its variance. The second term cancels the
// noise's own contribution to the squared difference, so two pixels with the
// same expectation have an expected distance of 0.
//   y(q) ~ beta0 + sum_j beta_j (g_j(q) - g_j(p))  (weighted least squares,
// per colour channel, g_j the guides' same channel), and the estimate at p is
// beta0. A small ridge on the slopes, relative to each guide's weighted
// spread, keeps flat windows well posed.
//
// The work runs over tiles, each tile over every offset; a tile's sums stay
// in cache, and the memory is the tile's, not the image's.
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/window_filter.h"

namespace gkf {

struct CrossRegressionSettings {
    /// Window half-widths, ascending: one estimate for each (nested windows
    /// share one pass over the largest's offsets, cross_regression_tile).
    std::vector<int> radii = {8};
    int patch_radius       = 3;    // NL-means patch half-width
    float k                = 1.0f; // NL-means bandwidth, in standard deviations
    float ridge            = 1e-3f;
    int largest_radius() const { return radii.back(); }
};

/// Planar RGB views of the data of one regression.
struct RegressionInputs {
    Planes3View target;        // the noisy values to fit
    Planes3View weight_source; // the buffer the NL-means weights come from
    Planes3View variance;      // of weight_source's values
    std::vector<Planes3View> guides;
};

namespace detail {

constexpr int kMaxGuides = 3;
constexpr int kMaxTerms  = kMaxGuides + 1;

/// The sums of one pixel-channel's normal equations: sum w x_i x_j for
/// i <= j, then sum w x_i y, x_0 = 1.
constexpr int num_sums(int guides)
{
    const int m = guides + 1;
    return m * (m + 1) / 2 + m;
}

/// Where solve_row reads sum w x_a x_b (a <= b) in a pixel-channel's sums.
constexpr int square_entry(int a, int b, int guides)
{
    return a * (guides + 1) - a * (a - 1) / 2 + (b - a);
}

/// Solves the normal equations of the pixels [0, n) of one row, M = guides + 1
/// unknowns each: pixel x's entries (num_sums order) are sums[e * stride + x],
/// and beta[i][x] gets its coefficient i, the intercept and then the slope on
/// each guide. With kLeverage, leverage[x] gets (A^-1)_00: the intercept's
/// derivative with respect to the centre pixel's own value (whose weight is
/// 1), with the weights held fixed, which Stein's unbiased risk estimate needs
/// (volume.cpp). From the factors: A^-1 = L^-T D^-1 L^-1, so (A^-1)_00 is
/// sum_k z_k^2 / d_k with z = L^-1 e_0. In double, by LDL^T without pivoting, which is
/// stable because the system is positive definite: the centre pixel's weight is 1 (to
/// 1e-6, weight_exp2's error), so the sum of the weights is positive, and the ridge lifts
/// the slopes' diagonal above the Gram matrix's. One loop over the pixels, its inner
/// loops unrolled, so that the compiler vectorises it: 6 ns a pixel-channel against 60
/// for the pivoting solver it replaced, whose output on Cloud at 400^2 it gives bit for
/// bit.
template <int M, bool kLeverage = false>
inline void solve_row(const float* __restrict sums, size_t stride, int n, float ridge,
                      float* __restrict const* beta, float* __restrict leverage = nullptr)
{
    for (int x = 0; x < n; ++x) {
        double a[M][M], b[M]; // a's lower triangle: the matrix, then L (unit diagonal)
        int e = 0;
#pragma GCC unroll 4
        for (int i = 0; i < M; ++i)
#pragma GCC unroll 4
            for (int j = i; j < M; ++j)
                a[j][i] = sums[size_t(e++) * stride + size_t(x)];
#pragma GCC unroll 4
        for (int i = 0; i < M; ++i)
            b[i] = sums[size_t(e++) * stride + size_t(x)];
#pragma GCC unroll 4
        for (int i = 1; i < M; ++i)
            a[i][i] += ridge * (1e-8 * a[0][0] + a[i][i]) + 1e-12;
        double d[M], inverse_d[M];
#pragma GCC unroll 4
        for (int j = 0; j < M; ++j) {
            d[j] = a[j][j];
#pragma GCC unroll 4
            for (int k = 0; k < j; ++k)
                d[j] -= a[j][k] * a[j][k] * d[k];
            inverse_d[j] = 1.0 / d[j];
#pragma GCC unroll 4
            for (int i = j + 1; i < M; ++i) {
                double v = a[i][j];
#pragma GCC unroll 4
                for (int k = 0; k < j; ++k)
                    v -= a[i][k] * a[j][k] * d[k];
                a[i][j] = v * inverse_d[j];
            }
        }
#pragma GCC unroll 4
        for (int i = 0; i < M; ++i)
#pragma GCC unroll 4
            for (int k = 0; k < i; ++k)
                b[i] -= a[i][k] * b[k];
#pragma GCC unroll 4
        for (int i = M - 1; i >= 0; --i) {
            b[i] *= inverse_d[i];
#pragma GCC unroll 4
            for (int k = i + 1; k < M; ++k)
                b[i] -= a[k][i] * b[k];
        }
#pragma GCC unroll 4
        for (int i = 0; i < M; ++i)
            beta[i][x] = float(b[i]);
        if constexpr (kLeverage) {
            double z[M], inverse00 = inverse_d[0];
            z[0] = 1;
#pragma GCC unroll 4
            for (int i = 1; i < M; ++i) {
                z[i] = 0;
#pragma GCC unroll 4
                for (int k = 0; k < i; ++k)
                    z[i] -= a[i][k] * z[k];
                inverse00 += z[i] * z[i] * inverse_d[i];
            }
            leverage[x] = float(inverse00);
        }
    }
}

/// solve_row for `guides` guides (at most kMaxGuides), with the leverage
/// where `leverage` is not null.
inline void solve_row(const float* sums, size_t stride, int n, int guides, float ridge,
                      float* const* beta, float* leverage = nullptr)
{
    auto solve = [&](auto unknowns) {
        constexpr int M = decltype(unknowns)::value;
        if (leverage)
            solve_row<M, true>(sums, stride, n, ridge, beta, leverage);
        else
            solve_row<M>(sums, stride, n, ridge, beta);
    };
    switch (guides) {
    case 0:
        solve(std::integral_constant<int, 1>());
        break;
    case 1:
        solve(std::integral_constant<int, 2>());
        break;
    case 2:
        solve(std::integral_constant<int, 3>());
        break;
    default:
        solve(std::integral_constant<int, 4>());
        break;
    }
}

/// Box mean over (2f+1) along a row of `n`, clipped at the ends. `in` has f
/// zeros before and after its n values, so the sum of each window is 2f+1
/// shifted, vectorisable adds; `inv_count[x]` is 1 / the clipped window's size.
inline void box_row(const float* __restrict in, int n, int f,
                    const float* __restrict inv_count, float* __restrict out)
{
    for (int x = 0; x < n; ++x)
        out[x] = in[x];
    for (int o = 1; o <= 2 * f; ++o)
        for (int x = 0; x < n; ++x)
            out[x] += in[x + o];
    for (int x = 0; x < n; ++x)
        out[x] *= inv_count[x];
}

} // namespace detail

/// A rectangle of output pixels: rows [y0, y1), columns [x0, x1).
struct Tile {
    int x0, x1, y0, y1;
};

/// Where one window's fit goes, per pixel p and channel: its intercept (the
/// estimate at p) and, unless they are empty, per guide j: its slope, and
/// the weighted mean and mean square of the regressor g_j(q) - g_j(p) over
/// the window (where the fit has its data). The last three apply the local
/// linear model at other pixels (reduced_resolution.h).
struct WindowFit {
    Planes3* intercept = nullptr;
    std::vector<Planes3*> slopes, offset_mean, offset_square;
    /// If not null: per pixel and channel, the intercept's derivative with
    /// respect to the pixel's own value (solve_row's leverage).
    Planes3* leverage = nullptr;

    /// Each list empty or one plane a guide.
    bool valid(size_t guides) const
    {
        for (const auto* planes : {&slopes, &offset_mean, &offset_square})
            if (!planes->empty() && planes->size() != guides) return false;
        return intercept && offset_mean.size() == offset_square.size();
    }
};

/// The per-pixel distance of the pixels [xa, xb) of row y to their neighbours
/// at offset (dx, dy), q clamped into the image (a patch that reaches past the
/// border compares with the edge pixels); out[x - xa].
inline void distance_row(const RegressionInputs& in, int width, int height, int y, int xa,
                         int xb, int dx, int dy, float k2, float* __restrict out)
{
    const int qy     = std::clamp(y + dy, 0, height - 1);
    const size_t row = size_t(y) * width, qrow = size_t(qy) * width;
    const float scale = 1.0f / 3;
    auto pixel        = [&](int x, int qx) {
        float d = 0;
        for (int c = 0; c < 3; ++c) {
            const float vp = in.variance.c[c][row + x], vq = in.variance.c[c][qrow + qx];
            const float du =
                in.weight_source.c[c][row + x] - in.weight_source.c[c][qrow + qx];
            d += (du * du - (vp + std::min(vp, vq))) / (1e-10f + (vp + vq) * k2);
        }
        return d * scale;
    };
    // [x_lo, x_hi): where q = p + dx lies in the image and needs no clamp.
    const int x_lo = std::clamp(-dx, xa, xb), x_hi = std::clamp(width - dx, x_lo, xb);
    for (int x = xa; x < x_lo; ++x)
        out[x - xa] = pixel(x, std::clamp(x + dx, 0, width - 1));
    // None needs no clamp where |dx| exceeds the image (found by fuzzing: q
    // would point before the plane, undefined even when nothing is read).
    if (x_lo < x_hi) {
        // Both p and q indices stay inside the planes: q = p + dx >= 0 here.
        const size_t p = row + size_t(x_lo), q = qrow + size_t(x_lo + dx);
        const float* __restrict u[3]  = {in.weight_source.c[0] + p,
                                         in.weight_source.c[1] + p,
                                         in.weight_source.c[2] + p};
        const float* __restrict uq[3] = {in.weight_source.c[0] + q,
                                         in.weight_source.c[1] + q,
                                         in.weight_source.c[2] + q};
        const float* __restrict v[3]  = {in.variance.c[0] + p, in.variance.c[1] + p,
                                         in.variance.c[2] + p};
        const float* __restrict vq[3] = {in.variance.c[0] + q, in.variance.c[1] + q,
                                         in.variance.c[2] + q};
        float* __restrict o           = out + (x_lo - xa);
        for (int i = 0, n = x_hi - x_lo; i < n; ++i) {
            float d = 0;
            for (int c = 0; c < 3; ++c) {
                const float du = u[c][i] - uq[c][i];
                d += (du * du - (v[c][i] + std::min(v[c][i], vq[c][i]))) /
                     (1e-10f + (v[c][i] + vq[c][i]) * k2);
            }
            o[i] = d * scale;
        }
    }
    for (int x = x_hi; x < xb; ++x)
        out[x - xa] = pixel(x, std::clamp(x + dx, 0, width - 1));
}

/// Adds w * x_i x_j and w * x_i y of the pixels [x_lo, x_hi) of row y at one
/// offset into their sums, for each channel. weight[x - x0] and
/// row_sums[(c * nsums + e) * stride + x - x0] belong to pixel x. Each sum is
/// one loop over contiguous x, which GCC vectorises (it does not vectorise one
/// loop over all the sums: 1.7x slower). accumulate_rows, the hot loop, does
/// the same for several offsets with explicit vectors; this one does the
/// window's borders and the offsets left over.
inline void accumulate_row(const RegressionInputs& in, int width, int y, int dx, int dy,
                           int x0, int x_lo, int x_hi, size_t stride,
                           const float* __restrict weight, float* __restrict row_sums,
                           float* __restrict scratch)
{
    const int guides = int(in.guides.size());
    const int nsums  = detail::num_sums(guides);
    const size_t p0  = size_t(y) * width + size_t(x_lo);
    const size_t q0  = size_t(y + dy) * width + size_t(x_lo + dx); // inside: checked
    const int n      = x_hi - x_lo;
    for (int c = 0; c < 3; ++c) {
        // Scratch rows: the guide differences.
        float* __restrict dg[detail::kMaxGuides];
        for (int j = 0; j < guides; ++j) {
            dg[j]                      = scratch + size_t(j) * stride;
            const float* __restrict gq = in.guides[size_t(j)].c[c] + q0;
            const float* __restrict gp = in.guides[size_t(j)].c[c] + p0;
            for (int i = 0; i < n; ++i)
                dg[j][i] = gq[i] - gp[i];
        }
        const float* __restrict yq = in.target.c[c] + q0;
        const float* __restrict w  = weight + (x_lo - x0);
        float* __restrict acc      = row_sums + size_t(c) * nsums * stride + (x_lo - x0);
        // Entry order as solve_row reads it: (0,0), (0,1).., (1,1).., then x_i y.
        int e = 0;
        for (int a = 0; a <= guides; ++a)
            for (int b = a; b <= guides; ++b, ++e) {
                float* __restrict out = acc + size_t(e) * stride;
                if (a == 0 && b == 0)
                    for (int i = 0; i < n; ++i)
                        out[i] += w[i];
                else if (a == 0)
                    for (int i = 0; i < n; ++i)
                        out[i] += w[i] * dg[b - 1][i];
                else
                    for (int i = 0; i < n; ++i)
                        out[i] += w[i] * dg[a - 1][i] * dg[b - 1][i];
            }
        for (int a = 0; a <= guides; ++a, ++e) {
            float* __restrict out = acc + size_t(e) * stride;
            if (a == 0)
                for (int i = 0; i < n; ++i)
                    out[i] += w[i] * yq[i];
            else
                for (int i = 0; i < n; ++i)
                    out[i] += w[i] * dg[a - 1][i] * yq[i];
        }
    }
}

namespace detail {

/// What one offset adds to a pixel-channel's sums, on a vector of pixels or
/// on one: x_0 = 1, x_j = the guide differences, y the target. Each term is
/// computed as accumulate_row's scalar loop computes it, sum + (w x_a) x_b,
/// which the compiler fuses into one FMA where the ISA has it, as madd does:
/// both give the same sums, bit for bit.
template <int G, class V>
struct RegressionTerms {
    V w, y;
    V x[G + 1]; // x[j], j >= 1: the guide differences (x[0] = 1 is implicit)

    /// sum + w x_a x_b (a <= b).
    V add_square(int a, int b, const V& sum) const
    {
        if (a == 0 && b == 0) return sum + w;
        if (a == 0) return multiply_add(w, x[b], sum);
        return multiply_add(w * x[a], x[b], sum);
    }
    /// sum + w x_a y.
    V add_target(int a, const V& sum) const
    {
        return a == 0 ? multiply_add(w, y, sum) : multiply_add(w * x[a], y, sum);
    }

private:
    static V multiply_add(const V& a, const V& b, const V& c)
    {
        if constexpr (std::is_same_v<V, float>)
            return c + a * b; // contracted to fmaf exactly where accumulate_row's is
        else
            return OIIO::simd::madd(a, b, c);
    }
};

template <class V>
V load_lanes(const float* at)
{
    if constexpr (std::is_same_v<V, float>)
        return *at;
    else
        return V(at);
}

template <class V>
void store_lanes(const V& v, float* at)
{
    if constexpr (std::is_same_v<V, float>)
        *at = v;
    else
        v.store(at);
}

/// accumulate_rows for one channel and G guides: pixels [0, n) of the row
/// whose own values start at p0 and whose offsets' values start at q0[k].
template <int N, int G>
inline void accumulate_channel(const RegressionInputs& in, int c, size_t p0,
                               const size_t* q0, int n, size_t stride,
                               const float* const* w, float* __restrict acc)
{
    auto terms = [&](auto lanes, int k, int i) {
        using V = decltype(lanes);
        RegressionTerms<G, V> t;
        t.w    = load_lanes<V>(w[k] + i);
        t.y    = load_lanes<V>(in.target.c[c] + q0[k] + size_t(i));
        t.x[0] = V(1.0f); // not read: the terms of x_0 are written without it
        for (int j = 0; j < G; ++j)
            t.x[j + 1] = load_lanes<V>(in.guides[size_t(j)].c[c] + q0[k] + size_t(i)) -
                         load_lanes<V>(in.guides[size_t(j)].c[c] + p0 + size_t(i));
        return t;
    };
    // Each sum loaded once, its N terms added in the offsets' order, stored.
    auto add_all = [&](const auto* t, int i) {
        using V     = std::remove_const_t<decltype(t->w)>;
        auto update = [&](int e, auto&& add) {
            float* at = acc + size_t(e) * stride + size_t(i);
            V sum     = load_lanes<V>(at);
            for (int k = 0; k < N; ++k)
                sum = add(t[k], sum);
            store_lanes(sum, at);
        };
        int e = 0;
        for (int a = 0; a <= G; ++a)
            for (int b = a; b <= G; ++b, ++e)
                update(e, [&](const auto& terms_k, const V& sum) {
                    return terms_k.add_square(a, b, sum);
                });
        for (int a = 0; a <= G; ++a, ++e)
            update(e, [&](const auto& terms_k, const V& sum) {
                return terms_k.add_target(a, sum);
            });
    };
    int i = 0;
    for (; i + kLanes <= n; i += kLanes) {
        RegressionTerms<G, vfloat> t[N];
        for (int k = 0; k < N; ++k)
            t[k] = terms(vfloat(), k, i);
        add_all(t, i);
    }
    for (; i < n; ++i) {
        RegressionTerms<G, float> t[N];
        for (int k = 0; k < N; ++k)
            t[k] = terms(0.0f, k, i);
        add_all(t, i);
    }
}

} // namespace detail

/// accumulate_row for `N` offsets (dx0 + k, dy), k < N, at once over the
/// pixels [x_lo, x_hi) where all of them lie inside the image, all sums of a
/// pixel in one loop. accumulate_row's loop per sum is bound by its loads and
/// stores: here each input is loaded once per offset, and each sum once for
/// the N offsets. Every sum still receives its terms in the order of the
/// offsets, so the result is the same, bit for bit.
template <int N>
inline void accumulate_rows(const RegressionInputs& in, int width, int y, int dx0, int dy,
                            int x0, int x_lo, int x_hi, size_t stride,
                            const float* const* weights, float* __restrict row_sums)
{
    const int guides = int(in.guides.size());
    const int nsums  = detail::num_sums(guides);
    const size_t p0  = size_t(y) * width + size_t(x_lo);
    size_t q0[N];
    const float* w[N];
    for (int k = 0; k < N; ++k) {
        q0[k] = size_t(y + dy) * width + size_t(x_lo + dx0 + k);
        w[k]  = weights[k] + (x_lo - x0);
    }
    for (int c = 0; c < 3; ++c) {
        float* acc = row_sums + size_t(c) * nsums * stride + (x_lo - x0);
        switch (guides) { // accumulate_offsets takes no guides one offset at a time
        case 1:
            detail::accumulate_channel<N, 1>(in, c, p0, q0, x_hi - x_lo, stride, w, acc);
            break;
        case 2:
            detail::accumulate_channel<N, 2>(in, c, p0, q0, x_hi - x_lo, stride, w, acc);
            break;
        default:
            detail::accumulate_channel<N, 3>(in, c, p0, q0, x_hi - x_lo, stride, w, acc);
            break;
        }
    }
}

/// Offsets of one row of the window taken together by accumulate_rows.
constexpr int kOffsetsPerPass = 4;

/// Adds the terms of the offsets (dx0 + k, dy), k < count <= kOffsetsPerPass,
/// for row y of the tile [x0, x1): all of them at once (if there are three or
/// four) where they are all inside the image, one at a time at the left and
/// right ends where some are not, and one at a time if fewer. Each pixel gets
/// its terms in the order of k either way.
inline void accumulate_offsets(const RegressionInputs& in, int width, int y, int dx0,
                               int dy, int count, int x0, int x1, size_t stride,
                               const float* const* weights, float* __restrict row_sums,
                               float* __restrict scratch)
{
    int lo[kOffsetsPerPass], hi[kOffsetsPerPass];
    for (int k = 0; k < count; ++k) {
        lo[k] = std::max(x0, -(dx0 + k));        // falls as k grows
        hi[k] = std::min(x1, width - (dx0 + k)); // falls too
    }
    auto one = [&](int k, int a, int b) {
        if (a < b)
            accumulate_row(in, width, y, dx0 + k, dy, x0, a, b, stride, weights[k],
                           row_sums, scratch);
    };
    const int common_lo = lo[0], common_hi = hi[count - 1];
    if (count < 3 || common_lo >= common_hi || in.guides.empty()) {
        for (int k = 0; k < count; ++k)
            one(k, lo[k], hi[k]);
        return;
    }
    for (int k = 0; k < count; ++k)
        one(k, lo[k], std::min(hi[k], common_lo));
    // Three at once too: every row of a 3x3 window (the half-resolution
    // path's full-resolution candidate) has three offsets.
    if (count == kOffsetsPerPass)
        accumulate_rows<kOffsetsPerPass>(in, width, y, dx0, dy, x0, common_lo, common_hi,
                                         stride, weights, row_sums);
    else
        accumulate_rows<3>(in, width, y, dx0, dy, x0, common_lo, common_hi, stride,
                           weights, row_sums);
    for (int k = 0; k < count; ++k)
        one(k, std::max(lo[k], common_hi), hi[k]);
}

/// Adds the terms of the offsets (dx0 + k, dy), k < count, that lie in the
/// window of radius `radius` (accumulate_offsets for that part of them).
inline void accumulate_in_window(const RegressionInputs& in, int width, int y, int dx0,
                                 int dy, int count, int radius, int x0, int x1,
                                 size_t stride, const float* const* weights,
                                 float* __restrict row_sums, float* __restrict scratch)
{
    const int first = std::max(dx0, -radius), last = std::min(dx0 + count - 1, radius);
    if (std::abs(dy) > radius || first > last) return;
    accumulate_offsets(in, width, y, first, dy, last - first + 1, x0, x1, stride,
                       weights + (first - dx0), row_sums, scratch);
}

/// out[i] for the pixels of `tile`: the regression fit over the window of
/// s.radii[i]. Each of its planes is planar RGB of the whole image. A
/// tile's sums are rows x columns x 27 floats a window, which is what has to
/// stay in cache while every offset of the window passes over them.
///
/// A weight depends on its offset and not on the window, so one pass over
/// the largest window's offsets serves the smaller ones too: their distances
/// and weights are computed once. Each window's sums get the terms of its own
/// offsets in raster order, the order a pass of its own would add them in, so
/// its estimate is the same, bit for bit.
inline void cross_regression_tile(const RegressionInputs& in, int width, int height,
                                  const Tile& tile, const CrossRegressionSettings& s,
                                  const std::vector<WindowFit>& out)
{
    using namespace detail;
    const int r = s.largest_radius(), f = s.patch_radius;
    const size_t windows = s.radii.size();
    const int guides     = int(in.guides.size());
    assert(out.size() == windows &&
           std::all_of(out.begin(), out.end(),
                       [&](const WindowFit& fit) { return fit.valid(size_t(guides)); }));
    const int nsums = num_sums(guides);
    const int rows = tile.y1 - tile.y0, cols = tile.x1 - tile.x0;
    // Distances cover the tile and the patch's reach around it.
    const int d0 = std::max(0, tile.y0 - f), d1 = std::min(height, tile.y1 + f);
    const int xa = std::max(0, tile.x0 - f), xb = std::min(width, tile.x1 + f);
    const int drows = d1 - d0, dcols = xb - xa;
    const size_t stride = size_t(cols) + kLanes; // whole vectors at a row's end
    // Raw distance rows with f zeros on either side, for box_row.
    const size_t raw_stride = size_t(dcols) + 2 * size_t(f);
    std::vector<float> raw(size_t(drows) * raw_stride, 0.0f);
    std::vector<float> horizontal[kOffsetsPerPass], weight[kOffsetsPerPass];
    for (int k = 0; k < kOffsetsPerPass; ++k) {
        horizontal[k].assign(size_t(drows) * size_t(dcols), 0.0f);
        weight[k].assign(stride, 0.0f);
    }
    const float* weights[kOffsetsPerPass];
    for (int k = 0; k < kOffsetsPerPass; ++k)
        weights[k] = weight[k].data();
    std::vector<float> distance(stride, 0.0f);
    std::vector<float> scratch(size_t(std::max(1, guides)) * stride);
    std::vector<float> inv_count(static_cast<size_t>(dcols));
    for (int x = xa; x < xb; ++x)
        inv_count[size_t(x - xa)] =
            1.0f / float(std::min(width - 1, x + f) - std::max(0, x - f) + 1);
    // Per window, tile row, channel and entry, a row of sums.
    const size_t row_sums = 3 * size_t(nsums) * stride;
    std::vector<std::vector<float>> sums(
        windows, std::vector<float>(size_t(rows) * row_sums, 0.0f));
    const float k2 = s.k * s.k;

    for (int dy = -r; dy <= r; ++dy)
        for (int dx0 = -r; dx0 <= r; dx0 += kOffsetsPerPass) {
            const int count = std::min(kOffsetsPerPass, r - dx0 + 1);
            for (int k = 0; k < count; ++k)
                for (int y = d0; y < d1; ++y) {
                    float* row = &raw[size_t(y - d0) * raw_stride];
                    distance_row(in, width, height, y, xa, xb, dx0 + k, dy, k2, row + f);
                    box_row(row, dcols, f, inv_count.data(),
                            &horizontal[k][size_t(y - d0) * size_t(dcols)]);
                }
            for (int y = tile.y0; y < tile.y1; ++y) {
                const int qy = y + dy;
                if (qy < 0 || qy >= height) continue;
                // The vertical box mean of the patch distances, then the weights.
                const int lo = std::max(d0, y - f), hi = std::min(d1 - 1, y + f);
                const vfloat scale(-float(M_LOG2E) / float(hi - lo + 1));
                for (int k = 0; k < count; ++k) {
                    std::fill(distance.begin(), distance.end(), 0.0f);
                    for (int yy = lo; yy <= hi; ++yy) {
                        const float* __restrict h =
                            &horizontal[k][size_t(yy - d0) * size_t(dcols) +
                                           size_t(tile.x0 - xa)];
                        float* __restrict d = distance.data();
                        for (int x = 0; x < cols; ++x)
                            d[x] += h[x];
                    }
                    for (int x = 0; x < cols; x += kLanes) {
                        const vfloat d(&distance[size_t(x)]);
                        weight_exp2(OIIO::simd::min(d * scale, vfloat::Zero()))
                            .store(&weight[k][size_t(x)]);
                    }
                }
                for (size_t i = 0; i < windows; ++i)
                    accumulate_in_window(in, width, y, dx0, dy, count, s.radii[i],
                                         tile.x0, tile.x1, stride, weights,
                                         &sums[i][size_t(y - tile.y0) * row_sums],
                                         scratch.data());
            }
        }
    // The slopes go to scratch rows where the fit does not keep them.
    std::vector<float> unkept_slopes(size_t(kMaxGuides) * size_t(cols));
    for (size_t i = 0; i < windows; ++i)
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int c = 0; c < 3; ++c) {
                const float* channel_sums =
                    &sums[i][size_t(y - tile.y0) * row_sums + size_t(c) * nsums * stride];
                const size_t at0       = size_t(y) * width + size_t(tile.x0);
                const WindowFit& fit   = out[i];
                float* beta[kMaxTerms] = {&fit.intercept->c[c][at0]};
                for (int j = 0; j < guides; ++j)
                    beta[j + 1] = fit.slopes.empty()
                                      ? &unkept_slopes[size_t(j) * size_t(cols)]
                                      : &fit.slopes[size_t(j)]->c[c][at0];
                solve_row(channel_sums, stride, cols, guides, s.ridge, beta,
                          fit.leverage ? &fit.leverage->c[c][at0] : nullptr);
                // The weights sum to about 1 at least: the pixel's own is 1 (to 1e-6).
                const float* total = channel_sums;
                for (int j = 0; j < int(fit.offset_mean.size()); ++j) {
                    const float* mean = channel_sums + size_t(1 + j) * stride;
                    const float* square =
                        channel_sums +
                        size_t(square_entry(1 + j, 1 + j, guides)) * stride;
                    float* mean_out   = &fit.offset_mean[size_t(j)]->c[c][at0];
                    float* square_out = &fit.offset_square[size_t(j)]->c[c][at0];
                    for (int x = 0; x < cols; ++x) {
                        mean_out[x]   = mean[x] / total[x];
                        square_out[x] = square[x] / total[x];
                    }
                }
            }
}

/// An interleaved RGB image (3 floats a pixel, as a job's layers are), each
/// value read as `scale` times the one stored.
struct InterleavedRGB {
    const float* pixels = nullptr;
    float scale         = 1.0f;
    float at(size_t pixel, int c) const { return pixels[3 * pixel + size_t(c)] * scale; }
};

/// RegressionInputs as the job holds them: whole-image interleaved layers,
/// made planar a tile at a time (cross_regression_tile_compact), so that no
/// whole-image planes are held beside them (at 4K, 1 GB a light layer).
struct RegressionSources {
    InterleavedRGB target, weight_source, variance;
    std::vector<InterleavedRGB> guides;
};

/// Copies rows [r0, r1) x columns [c0, c1) of a width-wide interleaved image
/// into `storage` as three planes, (c1 - c0) wide.
inline Planes3View copy_region(const InterleavedRGB& in, int width, int r0, int r1,
                               int c0, int c1, std::vector<float>& storage)
{
    const size_t w = size_t(c1 - c0), n = w * size_t(r1 - r0);
    storage.resize(3 * n);
    for (int y = r0; y < r1; ++y) {
        const size_t first = size_t(y) * width + size_t(c0);
        float* out         = storage.data() + size_t(y - r0) * w;
        for (size_t x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                out[size_t(c) * n + x] = in.at(first + x, c);
    }
    return {{storage.data(), storage.data() + n, storage.data() + 2 * n}};
}

/// cross_regression_tile on a compact copy of what the tile reads: the tile
/// and the window's and patch's reach around it (clipped to the image, so the
/// borders are the image's). Rows of a 4K image are 16 kB apart, and the
/// window's 27 rows of 15 planes touch more pages than the TLB holds: per
/// pixel, 4096^2 cost 1.4x of 400^2 reading the image in place.
inline void cross_regression_tile_compact(const RegressionSources& in, int width,
                                          int height, const Tile& tile,
                                          const CrossRegressionSettings& s,
                                          const std::vector<WindowFit>& out)
{
    assert(!s.radii.empty() && std::is_sorted(s.radii.begin(), s.radii.end()));
    const int reach = s.largest_radius() + s.patch_radius;
    const int r0 = std::max(0, tile.y0 - reach), r1 = std::min(height, tile.y1 + reach);
    const int c0 = std::max(0, tile.x0 - reach), c1 = std::min(width, tile.x1 + reach);
    const int w = c1 - c0, h = r1 - r0;
    std::vector<float> storage[3 + detail::kMaxGuides];
    RegressionInputs local{
        copy_region(in.target, width, r0, r1, c0, c1, storage[0]),
        copy_region(in.weight_source, width, r0, r1, c0, c1, storage[1]),
        copy_region(in.variance, width, r0, r1, c0, c1, storage[2]),
        {}};
    for (size_t j = 0; j < in.guides.size(); ++j)
        local.guides.push_back(
            copy_region(in.guides[j], width, r0, r1, c0, c1, storage[3 + j]));
    // Local planes for every plane of `out`, in the same shape: (to, from)
    // pairs. Reserved, so that the pointers stay valid (WindowFit::valid).
    assert(std::all_of(out.begin(), out.end(), [&](const WindowFit& fit) {
        return fit.valid(in.guides.size());
    }));
    std::vector<Planes3> local_planes;
    local_planes.reserve(out.size() * (2 + 3 * detail::kMaxGuides));
    std::vector<std::pair<Planes3*, const Planes3*>> copies;
    auto local_of = [&](Planes3* whole) {
        local_planes.emplace_back(w, h, 0);
        copies.emplace_back(whole, &local_planes.back());
        return &local_planes.back();
    };
    std::vector<WindowFit> local_out;
    for (const WindowFit& fit : out) {
        WindowFit local_fit{local_of(fit.intercept), {}, {}, {}, nullptr};
        if (fit.leverage) local_fit.leverage = local_of(fit.leverage);
        for (Planes3* plane : fit.slopes)
            local_fit.slopes.push_back(local_of(plane));
        for (Planes3* plane : fit.offset_mean)
            local_fit.offset_mean.push_back(local_of(plane));
        for (Planes3* plane : fit.offset_square)
            local_fit.offset_square.push_back(local_of(plane));
        local_out.push_back(std::move(local_fit));
    }
    const Tile local_tile{tile.x0 - c0, tile.x1 - c0, tile.y0 - r0, tile.y1 - r0};
    cross_regression_tile(local, w, h, local_tile, s, local_out);
    for (const auto& [whole, part] : copies)
        for (int c = 0; c < 3; ++c)
            for (int y = tile.y0; y < tile.y1; ++y)
                std::copy_n(part->c[c].data() + size_t(y - r0) * w + size_t(tile.x0 - c0),
                            tile.x1 - tile.x0, &whole->c[c][size_t(y) * width + tile.x0]);
}

} // namespace gkf
