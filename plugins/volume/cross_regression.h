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
// The work runs over bands of rows, each band over every offset; a band's
// sums stay in cache, and the memory is the band's, not the image's.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/window_filter.h"

namespace gkf {

struct CrossRegressionSettings {
    int radius       = 8;    // window half-width
    int patch_radius = 3;    // NL-means patch half-width
    float k          = 1.0f; // NL-means bandwidth, in standard deviations
    float ridge      = 1e-3f;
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
inline int num_sums(int guides)
{
    const int m = guides + 1;
    return m * (m + 1) / 2 + m;
}

/// Solves the (m x m) symmetric system in double with partial pivoting and
/// returns the intercept.
inline float solve_intercept(const float* sums, int guides, float ridge)
{
    const int m = guides + 1;
    double a[kMaxTerms][kMaxTerms + 1];
    int s = 0;
    for (int i = 0; i < m; ++i)
        for (int j = i; j < m; ++j)
            a[i][j] = a[j][i] = sums[s++];
    for (int i = 0; i < m; ++i)
        a[i][m] = sums[s++];
    for (int i = 1; i < m; ++i)
        a[i][i] += ridge * (1e-8 * a[0][0] + a[i][i]) + 1e-12;
    for (int col = 0; col < m; ++col) {
        int pivot = col;
        for (int r = col + 1; r < m; ++r)
            if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
        std::swap(a[col], a[pivot]);
        if (std::abs(a[col][col]) < 1e-300) return 0;
        for (int r = col + 1; r < m; ++r) {
            const double f = a[r][col] / a[col][col];
            for (int c = col; c <= m; ++c)
                a[r][c] -= f * a[col][c];
        }
    }
    double x[kMaxTerms];
    for (int i = m - 1; i >= 0; --i) {
        double v = a[i][m];
        for (int j = i + 1; j < m; ++j)
            v -= a[i][j] * x[j];
        x[i] = v / a[i][i];
    }
    return float(x[0]);
}

/// Box mean over (2f+1) along a row of `n`, clipped at the ends.
inline void box_row(const float* in, int n, int f, float* out)
{
    float sum = 0;
    int lo = 0, hi = -1; // the window [lo, hi] of the running sum
    for (int x = 0; x < n; ++x) {
        const int want_hi = std::min(n - 1, x + f), want_lo = std::max(0, x - f);
        while (hi < want_hi)
            sum += in[++hi];
        while (lo < want_lo)
            sum -= in[lo++];
        out[x] = sum / float(hi - lo + 1);
    }
}

} // namespace detail

/// out(p) for the rows [y0, y1): the regression estimate at every pixel.
/// `out` is planar RGB of the whole image.
inline void cross_regression_band(const RegressionInputs& in, int width, int height,
                                  int y0, int y1, const CrossRegressionSettings& s,
                                  Planes3& out)
{
    using namespace detail;
    const int r = s.radius, f = s.patch_radius;
    const int guides = int(in.guides.size());
    const int nsums  = num_sums(guides);
    const int rows   = y1 - y0;
    // Distance rows cover the band and the patch's reach above and below it.
    const int d0 = std::max(0, y0 - f), d1 = std::min(height, y1 + f);
    const int drows = d1 - d0;
    std::vector<float> raw(size_t(drows) * width), horizontal(size_t(drows) * width);
    std::vector<float> weight(static_cast<size_t>(width));
    std::vector<float> sums(size_t(rows) * width * 3 * nsums, 0.0f);

    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            // Per-pixel distances, with q clamped into the image: a patch that
            // reaches past the border compares with the edge pixels.
            for (int y = d0; y < d1; ++y) {
                const int qy = std::clamp(y + dy, 0, height - 1);
                float* row   = &raw[size_t(y - d0) * width];
                for (int x = 0; x < width; ++x) {
                    const int qx   = std::clamp(x + dx, 0, width - 1);
                    const size_t p = size_t(y) * width + x, q = size_t(qy) * width + qx;
                    float d = 0;
                    for (int c = 0; c < 3; ++c) {
                        const float vp = in.variance.c[c][p], vq = in.variance.c[c][q];
                        const float du =
                            in.weight_source.c[c][p] - in.weight_source.c[c][q];
                        d += (du * du - (vp + std::min(vp, vq))) /
                             (1e-10f + (vp + vq) * s.k * s.k);
                    }
                    row[x] = d * (1.0f / 3);
                }
            }
            for (int y = 0; y < drows; ++y)
                box_row(&raw[size_t(y) * width], width, f,
                        &horizontal[size_t(y) * width]);
            for (int y = y0; y < y1; ++y) {
                const int qy = y + dy;
                if (qy < 0 || qy >= height) continue;
                // The vertical box mean of the patch distances, then the weights.
                const int lo = std::max(d0, y - f), hi = std::min(d1 - 1, y + f);
                const float inv_rows = 1.0f / float(hi - lo + 1);
                for (int x = 0; x < width; ++x) {
                    float d = 0;
                    for (int yy = lo; yy <= hi; ++yy)
                        d += horizontal[size_t(yy - d0) * width + x];
                    weight[x] = std::exp(-std::max(0.0f, d * inv_rows));
                }
                const int x_lo = std::max(0, -dx), x_hi = std::min(width, width - dx);
                for (int c = 0; c < 3; ++c) {
                    const float* target = in.target.c[c];
                    for (int x = x_lo; x < x_hi; ++x) {
                        const size_t p = size_t(y) * width + x,
                                     q = p + ptrdiff_t(dy) * width + dx;
                        const float w  = weight[x];
                        float xs[kMaxTerms];
                        xs[0] = 1;
                        for (int j = 0; j < guides; ++j)
                            xs[j + 1] = in.guides[size_t(j)].c[c][q] -
                                        in.guides[size_t(j)].c[c][p];
                        float* acc =
                            &sums[((size_t(y - y0) * width + x) * 3 + c) * nsums];
                        int k = 0;
                        for (int i = 0; i <= guides; ++i)
                            for (int j = i; j <= guides; ++j)
                                acc[k++] += w * xs[i] * xs[j];
                        const float yq = target[q];
                        for (int i = 0; i <= guides; ++i)
                            acc[k++] += w * xs[i] * yq;
                    }
                }
            }
        }
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < 3; ++c) {
                const float* acc = &sums[((size_t(y - y0) * width + x) * 3 + c) * nsums];
                out.c[c][size_t(y) * width + x] = solve_intercept(acc, guides, s.ridge);
            }
}

} // namespace gkf
