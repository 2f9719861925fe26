// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The noise of one render, estimated from the render itself, for a light that
// comes without half buffers or a variance layer (a production renderer's
// single frame). The guides are noise-free and the light is close to a linear
// function of them over a few pixels, so the residual of a local fit of the
// light on the guides is mostly noise. Per pixel p and channel:
//   r(p) = y(p) - (the unweighted least-squares fit of y on the guides in the
//          (2f+1)^2 window centred at p, evaluated at p),
// and for such a fit E r(p)^2 = sigma^2 (1 - h(p)), h its leverage at p (the
// hat matrix of least squares is a projection). So
//   variance(p) = mean of r^2 / mean of (1 - h), over (2m+1)^2 pixels around p.
// Measured on Cycles renders (docs/denoiser.md): the mean of the squares, not
// a robust spread (the median of r^2 / 0.455 underestimated the heavy-tailed
// Monte Carlo noise: E 0.566 against 0.458 on the cloud at 16 spp).
#pragma once

#include <algorithm>
#include <vector>

#include "cross_regression.h"
#include "reduced_resolution.h"

namespace gkf {

struct NoiseEstimateSettings {
    int fit_radius      = 3; // the local fit's window: 7x7
    int variance_radius = 1; // the mean of the squared residuals: 3x3
};

namespace detail {

/// Sums of a local region's values over clipped windows, from a summed-area
/// table in double (so that sums of squares of large guides keep their
/// differences).
class WindowSums {
public:
    WindowSums(int width, int height) : w_(width), h_(height), table_((w_ + 1) * (h_ + 1))
    {
    }
    /// Fills the table from value(x, y) over the region.
    template <class Value>
    void build(const Value& value)
    {
        for (int y = 0; y < h_; ++y) {
            double row = 0;
            for (int x = 0; x < w_; ++x) {
                row += value(x, y);
                at(x + 1, y + 1) = at(x + 1, y) + row;
            }
        }
    }
    /// The sum over [x0, x1) x [y0, y1).
    double sum(int x0, int y0, int x1, int y1) const
    {
        return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
    }

private:
    double& at(int x, int y) { return table_[size_t(y) * size_t(w_ + 1) + size_t(x)]; }
    double at(int x, int y) const
    {
        return table_[size_t(y) * size_t(w_ + 1) + size_t(x)];
    }
    int w_, h_;
    std::vector<double> table_;
};

/// Per pixel of `valid`, part of a local region w pixels wide: the squared
/// residual of the centred fit of `y` on `g` (planar guides) in the window
/// of radius f clipped to `valid`, and 1 - the fit's leverage at the pixel.
/// (estimate_variance passes the whole region, of which it reads the pixels
/// whose windows lie inside it or end at the image's edge.)
inline void local_residuals(const std::vector<float>& y,
                            const std::vector<std::vector<float>>& g, int w, int h, int f,
                            const Tile& valid, float ridge, std::vector<float>& squared,
                            std::vector<float>& one_minus_h)
{
    const int guides = int(g.size());
    const int nsums  = num_sums(guides);
    auto value       = [&](const std::vector<float>& plane, int x, int row) {
        return double(plane[size_t(row) * size_t(w) + size_t(x)]);
    };
    // The window sums: of g_j, g_j g_k (j <= k), y and g_j y.
    std::vector<WindowSums> of_g(size_t(guides), WindowSums(w, h)),
        of_gy(size_t(guides), WindowSums(w, h));
    std::vector<WindowSums> of_gg(size_t(guides * guides), WindowSums(w, h));
    WindowSums of_y(w, h);
    of_y.build([&](int x, int yy) { return value(y, x, yy); });
    for (int j = 0; j < guides; ++j) {
        of_g[size_t(j)].build([&](int x, int yy) { return value(g[size_t(j)], x, yy); });
        of_gy[size_t(j)].build(
            [&](int x, int yy) { return value(g[size_t(j)], x, yy) * value(y, x, yy); });
        for (int k = j; k < guides; ++k)
            of_gg[size_t(j * guides + k)].build([&](int x, int yy) {
                return value(g[size_t(j)], x, yy) * value(g[size_t(k)], x, yy);
            });
    }
    // One row at a time into solve_row's layout.
    std::vector<float> sums(size_t(nsums) * size_t(w));
    std::vector<float> beta_storage(size_t(kMaxTerms) * size_t(w));
    std::vector<float> leverage(static_cast<size_t>(w));
    float* beta[kMaxTerms];
    for (int i = 0; i < kMaxTerms; ++i)
        beta[i] = &beta_storage[size_t(i) * size_t(w)];
    squared.assign(size_t(w) * size_t(h), 0.0f);
    one_minus_h.assign(size_t(w) * size_t(h), 1.0f);
    for (int py = valid.y0; py < valid.y1; ++py) {
        const int y0 = std::max(valid.y0, py - f), y1 = std::min(valid.y1, py + f + 1);
        for (int px = valid.x0; px < valid.x1; ++px) {
            const int x0   = std::max(valid.x0, px - f),
                      x1   = std::min(valid.x1, px + f + 1);
            const double n = double((x1 - x0) * (y1 - y0));
            double gp[kMaxGuides], sg[kMaxGuides];
            for (int j = 0; j < guides; ++j) {
                gp[j] = value(g[size_t(j)], px, py);
                sg[j] = of_g[size_t(j)].sum(x0, y0, x1, y1);
            }
            const double sy = of_y.sum(x0, y0, x1, y1);
            // x_j = g_j(q) - g_j(p): the sums of the centred regressors.
            auto centred = [&](int a, int b) {
                if (a == 0 && b == 0) return n;
                if (a == 0) return sg[b - 1] - n * gp[b - 1];
                const int j = a - 1, k = b - 1;
                return of_gg[size_t(j * guides + k)].sum(x0, y0, x1, y1) - gp[j] * sg[k] -
                       gp[k] * sg[j] + n * gp[j] * gp[k];
            };
            int e = 0;
            for (int a = 0; a <= guides; ++a)
                for (int b = a; b <= guides; ++b)
                    sums[size_t(e++) * size_t(w) + size_t(px)] = float(centred(a, b));
            sums[size_t(e++) * size_t(w) + size_t(px)] = float(sy);
            for (int j = 0; j < guides; ++j)
                sums[size_t(e++) * size_t(w) + size_t(px)] =
                    float(of_gy[size_t(j)].sum(x0, y0, x1, y1) - gp[j] * sy);
        }
        const int n = valid.x1 - valid.x0;
        float* row_beta[kMaxTerms];
        for (int i = 0; i < kMaxTerms; ++i)
            row_beta[i] = beta[i] + valid.x0;
        solve_row(sums.data() + valid.x0, size_t(w), n, guides, ridge, row_beta,
                  leverage.data() + valid.x0);
        for (int px = valid.x0; px < valid.x1; ++px) {
            const size_t i = size_t(py) * size_t(w) + size_t(px);
            const float r  = y[i] - beta[0][px];
            squared[i]     = r * r;
            one_minus_h[i] = 1.0f - leverage[size_t(px)];
        }
    }
}

} // namespace detail

/// The variance of the pixel means of `in` (width x height, interleaved
/// RGB), estimated from the residuals of its fit on `guides` (the file's
/// comment); interleaved RGB. Tile by tile on `nthreads` threads, each on a
/// compact copy of what it reads.
inline RGBImage estimate_variance(const InterleavedRGB& in,
                                  const std::vector<InterleavedRGB>& guides, int width,
                                  int height, int nthreads,
                                  const NoiseEstimateSettings& s = {})
{
    constexpr int kTile    = 64;
    constexpr float kRidge = 1e-3f;
    const int f = s.fit_radius, m = s.variance_radius, reach = f + m;
    RGBImage out{width, height, std::vector<float>(size_t(width) * size_t(height) * 3)};
    const int tiles_x = (width + kTile - 1) / kTile,
              tiles_y = (height + kTile - 1) / kTile;
    for_each_index(tiles_x * tiles_y, nthreads, [&](int t) {
        const Tile tile{(t % tiles_x) * kTile, std::min(width, (t % tiles_x + 1) * kTile),
                        (t / tiles_x) * kTile,
                        std::min(height, (t / tiles_x + 1) * kTile)};
        // The region the tile reads, clipped to the image: local coordinates.
        const int r0 = std::max(0, tile.y0 - reach),
                  r1 = std::min(height, tile.y1 + reach);
        const int c0 = std::max(0, tile.x0 - reach),
                  c1 = std::min(width, tile.x1 + reach);
        const int w = c1 - c0, h = r1 - r0;
        const Tile valid{0, w, 0, h};
        std::vector<float> y(size_t(w) * size_t(h)), squared, one_minus_h;
        std::vector<std::vector<float>> g(guides.size(), y);
        for (int c = 0; c < 3; ++c) {
            for (int yy = 0; yy < h; ++yy)
                for (int xx = 0; xx < w; ++xx) {
                    const size_t local = size_t(yy) * size_t(w) + size_t(xx);
                    const size_t pixel =
                        size_t(r0 + yy) * size_t(width) + size_t(c0 + xx);
                    y[local] = in.at(pixel, c);
                    for (size_t j = 0; j < guides.size(); ++j)
                        g[j][local] = guides[j].at(pixel, c);
                }
            detail::local_residuals(y, g, w, h, f, valid, kRidge, squared, one_minus_h);
            detail::WindowSums of_squared(w, h), of_kept(w, h);
            of_squared.build([&](int x, int yy) {
                return double(squared[size_t(yy) * size_t(w) + size_t(x)]);
            });
            of_kept.build([&](int x, int yy) {
                return double(one_minus_h[size_t(yy) * size_t(w) + size_t(x)]);
            });
            for (int py = tile.y0; py < tile.y1; ++py)
                for (int px = tile.x0; px < tile.x1; ++px) {
                    const int x0 = std::max(0, px - c0 - m),
                              x1 = std::min(w, px - c0 + m + 1);
                    const int y0 = std::max(0, py - r0 - m),
                              y1 = std::min(h, py - r0 + m + 1);
                    // A window of fewer pixels than unknowns leaves no residual
                    // (1 - h = 0): the floor keeps the estimate finite there.
                    const double kept = std::max(0.05 * (x1 - x0) * (y1 - y0),
                                                 of_kept.sum(x0, y0, x1, y1));
                    out.pixels[3 * (size_t(py) * size_t(width) + size_t(px)) +
                               size_t(c)] =
                        float(std::max(0.0, of_squared.sum(x0, y0, x1, y1)) / kept);
                }
        }
    });
    return out;
}

} // namespace gkf
