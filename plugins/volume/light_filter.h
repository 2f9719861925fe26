// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// One light component of the volume filter: NL-means weights and the
// regression on the guides (cross_regression.h) in candidate windows, and
// the per-pixel choice between the candidates by an estimate of each one's
// error. A light comes either as two half buffers, means of disjoint halves
// of the samples with independent noise, or as one buffer:
// - halves: each half is fitted with weights from the other, and a
//   candidate's error is estimated from the other half's values (the dual
//   buffers of Rousselle et al. 2013);
// - one buffer: it is fitted with weights from itself, and a candidate's
//   error is Stein's unbiased risk estimate (Li, Wu and Chuang 2012),
//   |F - y|^2 - v + 2 v dF/dy, with dF/dy the fit's leverage at the pixel.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <mutex>
#include <utility>
#include <vector>

#include "common/plugin_job.h"
#include "cross_regression.h"
#include "reduced_resolution.h"

namespace gkf {

/// Reports progress through the host's callback from any worker thread, one
/// at a time, and remembers a request to stop.
class Progress {
public:
    Progress(const gkd_filter_job* job, int total) : job_(job), total_(total) {}
    /// One unit done; false once the host has asked to stop.
    void advance()
    {
        std::lock_guard<std::mutex> lock(mutex_);
        ++done_; // under the lock, so that the fractions reported only grow
        if (!stop_ && cancelled(job_, double(done_) / total_)) stop_ = true;
    }
    bool stopped() const { return stop_; }

private:
    const gkd_filter_job* job_;
    int total_;
    int done_ = 0;
    std::mutex mutex_;
    std::atomic<bool> stop_{false}; // read by every worker without the lock
};

// The work is split into tiles of 32 x 128 pixels: their sums (27 floats a
// pixel and window, 442 kB for one window) stay in a 512 kB L2 cache while
// every window offset passes over them, and the patch's reach around a tile
// (3 pixels each side) costs 5-20 % more distances. Whole-width bands of 32
// rows were 1.2x slower per pixel at 800^2 than at 400^2. The two windows'
// sums (884 kB) do not fit, but tiles of 16 and 24 rows, whose sums would,
// were not clearly faster at 400^2.
constexpr int kTileRows = 32, kTileCols = 128;

/// The tiles of a width x height image, row by row.
inline std::vector<Tile> tiles_of(int width, int height)
{
    std::vector<Tile> tiles;
    for (int y = 0; y < height; y += kTileRows)
        for (int x = 0; x < width; x += kTileCols)
            tiles.push_back(
                {x, std::min(width, x + kTileCols), y, std::min(height, y + kTileRows)});
    return tiles;
}

// The error estimate of one pixel is noise with a little bias in it: it is
// averaged over 25x25 pixels before the choice, and the choice over 13x13.
// (Measured on Cloud and Smoke, 160^2: 9x9 and 5x5 chose worse on Cloud at
// 16 spp than a fixed window.) At half resolution the choice is smoothed over
// 7x7 reduced pixels, about the same extent; the error keeps 25x25 of them
// (13x13, the same extent, chose worse: Cloud 16 spp E 0.333 against 0.325).
struct ChoiceRadii {
    int error, choice;
};
constexpr ChoiceRadii kFullResolutionChoice{12, 6};
constexpr ChoiceRadii kHalfResolutionChoice{12, 3};

/// The number of values of [i - r, i + r] inside [0, length).
inline int clipped_count(int i, int r, int length)
{
    return std::min(length - 1, i + r) - std::max(0, i - r) + 1;
}

/// Separable box mean of radius r over a w x h plane, clipped at the borders.
/// Each mean is its 2r + 1 values summed in order, as whole rows of shifted
/// adds: in memory order and vectorised, and exact where a running sum would
/// keep a residue of every outlier it passed (an error estimate of 1e12 leaves
/// 1e-4 in double, as large as a dark region's errors). Rows on `nthreads`
/// threads: each pass streams its planes once, and at 4096^2 that is
/// memory-bound.
inline std::vector<float> box_blur(const std::vector<float>& in, int w, int h, int r,
                                   int nthreads)
{
    std::vector<float> across(in.size()), out(in.size());
    // Along each row, from a copy with r zeros on either side.
    for_each_row(h, nthreads, [&](int y) {
        std::vector<float> padded(size_t(w) + 2 * size_t(r), 0.0f);
        std::copy_n(&in[size_t(y) * size_t(w)], w, &padded[size_t(r)]);
        float* row = &across[size_t(y) * size_t(w)];
        std::copy_n(padded.data(), w, row);
        for (int k = 1; k <= 2 * r; ++k)
            for (int x = 0; x < w; ++x)
                row[x] += padded[size_t(x + k)];
        for (int x = 0; x < w; ++x)
            row[x] /= float(clipped_count(x, r, w));
    });
    // Down the columns, a row at a time.
    for_each_row(h, nthreads, [&](int y) {
        const int lo = std::max(0, y - r), hi = std::min(h - 1, y + r);
        float* row = &out[size_t(y) * size_t(w)];
        std::copy_n(&across[size_t(lo) * size_t(w)], w, row);
        for (int k = lo + 1; k <= hi; ++k)
            for (int x = 0; x < w; ++x)
                row[x] += across[size_t(k) * size_t(w) + size_t(x)];
        for (int x = 0; x < w; ++x)
            row[x] /= float(hi - lo + 1);
    });
    return out;
}

/// One light's layers at the resolution its fit runs at.
struct LightLayers {
    int width = 0, height = 0;
    /// Two half buffers, whose noise is independent, or one buffer.
    std::vector<InterleavedRGB> buffers;
    InterleavedRGB variance; // of one buffer's pixel means
    std::vector<InterleavedRGB> guides;
    size_t pixels() const { return size_t(width) * size_t(height); }
    bool halves() const { return buffers.size() == 2; }
};

/// One candidate window's fits of each buffer: the intercepts (the
/// estimates) and, if asked for, per guide the slopes and the regressor's
/// weighted mean and mean square (WindowFit); of one buffer, the intercept's
/// leverage too (its error estimate needs it).
struct CandidateFits {
    std::vector<Planes3> intercept;
    std::vector<std::vector<Planes3>> slope, offset_mean, offset_square;
    Planes3 leverage;
};

/// Per pixel, the estimated squared error of one candidate, summed over the
/// channels and box-averaged over `radius`. Of halves: A's estimate against
/// B's values and B's against A's, less the halves' own variance (an
/// estimate independent of a half's noise). Of one buffer: Stein's unbiased
/// risk estimate, (F - y)^2 - v + 2 v h, with the weights taken as fixed.
inline std::vector<float> estimated_error(const CandidateFits& fit, const LightLayers& in,
                                          int radius, int nthreads)
{
    std::vector<float> e(in.pixels());
    for_each_row(in.height, nthreads, [&](int y) {
        const size_t end = size_t(y + 1) * size_t(in.width);
        for (size_t i = size_t(y) * size_t(in.width); i < end; ++i) {
            float sum = 0;
            for (int c = 0; c < 3; ++c) {
                const float v = in.variance.at(i, c);
                if (in.halves()) {
                    const float da = fit.intercept[0].c[c][i] - in.buffers[1].at(i, c);
                    const float db = fit.intercept[1].c[c][i] - in.buffers[0].at(i, c);
                    sum += 0.5f * (da * da + db * db) - v;
                } else {
                    const float d = fit.intercept[0].c[c][i] - in.buffers[0].at(i, c);
                    sum += d * d - v + 2 * v * fit.leverage.c[c][i];
                }
            }
            e[i] = sum;
        }
    });
    return box_blur(e, in.width, in.height, radius, nthreads);
}

/// Per pixel, the weight of the second of two candidates: the fraction of
/// its neighbourhood where its estimated error is the lower one. 0 everywhere
/// with one candidate.
inline std::vector<float> second_weight(const std::vector<CandidateFits>& fits,
                                        const LightLayers& in, ChoiceRadii radii,
                                        int nthreads)
{
    if (fits.size() != 2) return std::vector<float>(in.pixels(), 0.0f);
    const std::vector<float> first_error =
        estimated_error(fits[0], in, radii.error, nthreads);
    std::vector<float> second = estimated_error(fits[1], in, radii.error, nthreads);
    for (size_t i = 0; i < second.size(); ++i)
        second[i] = second[i] < first_error[i] ? 1.0f : 0.0f;
    return box_blur(second, in.width, in.height, radii.choice, nthreads);
}

/// Fits each buffer, weighted by the other half or by itself, for each
/// window radius in `settings` (one pass serves them all), with all of
/// CandidateFits if `whole_fits`, else the intercepts (and of one buffer
/// their leverage) only. Empty if the host asked to stop.
inline std::vector<CandidateFits> fit_candidates(const LightLayers& in,
                                                 const CrossRegressionSettings& settings,
                                                 bool whole_fits, int nthreads,
                                                 Progress& progress)
{
    const int w = in.width, h = in.height;
    const size_t buffers = in.buffers.size();
    std::vector<RegressionSources> sources;
    for (size_t k = 0; k < buffers; ++k)
        sources.push_back(
            {in.buffers[k], in.buffers[buffers - 1 - k], in.variance, in.guides});
    std::vector<CandidateFits> fits(settings.radii.size());
    std::vector<std::vector<WindowFit>> outputs(buffers); // per buffer, one per candidate
    for (CandidateFits& fit : fits) {
        fit.intercept.resize(buffers);
        fit.slope.resize(buffers);
        fit.offset_mean.resize(buffers);
        fit.offset_square.resize(buffers);
        if (!in.halves()) fit.leverage = Planes3(w, h, 0);
        for (size_t k = 0; k < buffers; ++k) {
            fit.intercept[k] = Planes3(w, h, 0);
            WindowFit out{
                &fit.intercept[k], {}, {}, {}, in.halves() ? nullptr : &fit.leverage};
            const std::pair<std::vector<Planes3>*, std::vector<Planes3*>*> per_guide[] = {
                {&fit.slope[k], &out.slopes},
                {&fit.offset_mean[k], &out.offset_mean},
                {&fit.offset_square[k], &out.offset_square}};
            for (const auto& [planes, views] : per_guide) {
                for (size_t j = 0; whole_fits && j < in.guides.size(); ++j)
                    planes->emplace_back(w, h, 0);
                for (Planes3& plane : *planes)
                    views->push_back(&plane);
            }
            outputs[k].push_back(std::move(out));
        }
    }
    const std::vector<Tile> tiles = tiles_of(w, h);
    const int ntiles              = int(tiles.size());
    for_each_index(
        int(buffers) * ntiles, nthreads,
        [&](int task) {
            if (progress.stopped()) return;
            const size_t k = size_t(task / ntiles);
            cross_regression_tile_compact(sources[k], w, h, tiles[size_t(task % ntiles)],
                                          settings, outputs[k]);
            progress.advance();
        },
        1);
    if (progress.stopped()) fits.clear();
    return fits;
}

/// A candidate's estimate at pixel i, channel c: the mean of its buffers'.
inline float estimate_of(const CandidateFits& fit, int c, size_t i)
{
    if (fit.intercept.size() == 1) return fit.intercept[0].c[c][i];
    return 0.5f * (fit.intercept[0].c[c][i] + fit.intercept[1].c[c][i]);
}

/// Writes into `out`, interleaved RGB, the first candidate's estimate
/// blended towards the last one's by `weight`; by rows on `nthreads` threads.
inline void write_blended_estimates(const std::vector<CandidateFits>& fits,
                                    const std::vector<float>& weight,
                                    const LightLayers& in, int nthreads, float* out)
{
    const CandidateFits &first = fits.front(), &last = fits.back();
    for_each_row(in.height, nthreads, [&](int y) {
        const size_t end = size_t(y + 1) * size_t(in.width);
        for (size_t i = size_t(y) * size_t(in.width); i < end; ++i)
            for (int c = 0; c < 3; ++c) {
                const float first_value = estimate_of(first, c, i),
                            last_value  = estimate_of(last, c, i);
                out[3 * i + size_t(c)] =
                    first_value + weight[i] * (last_value - first_value);
            }
    });
}

/// Filters one light at full resolution into `out` (interleaved RGB): the
/// blended estimates themselves.
inline bool filter_full_resolution(const LightLayers& in,
                                   const CrossRegressionSettings& settings, int nthreads,
                                   Progress& progress, float* out)
{
    const std::vector<CandidateFits> fits =
        fit_candidates(in, settings, false, nthreads, progress);
    if (fits.empty()) return false;
    write_blended_estimates(fits,
                            second_weight(fits, in, kFullResolutionChoice, nthreads), in,
                            nthreads, out);
    return true;
}

/// Keeps one candidate of `fits`: every plane of the first blended towards
/// the last one's by `weight`, in place, the others dropped. A mixture of the
/// fits' weighted data has the blend of their means and mean squares. In
/// place, because fresh memory is slow to fault in: at 4096^2 a half's fits
/// are 350 MB, and a blend into new planes (with the reduced fits still held)
/// raised the filter's peak by 0.9 GB. The leverage, needed only for the
/// choice, is not blended.
inline void blend_into_first(std::vector<CandidateFits>& fits,
                             const std::vector<float>& weight, int nthreads)
{
    if (fits.size() < 2) return;
    CandidateFits &first = fits.front(), &last = fits.back();
    std::vector<std::pair<Plane*, const Plane*>> planes; // into, towards
    auto add = [&](Planes3& into, const Planes3& towards) {
        for (int c = 0; c < 3; ++c)
            planes.emplace_back(&into.c[c], &towards.c[c]);
    };
    for (size_t k = 0; k < first.intercept.size(); ++k) {
        add(first.intercept[k], last.intercept[k]);
        for (size_t j = 0; j < first.slope[k].size(); ++j) {
            add(first.slope[k][j], last.slope[k][j]);
            add(first.offset_mean[k][j], last.offset_mean[k][j]);
            add(first.offset_square[k][j], last.offset_square[k][j]);
        }
    }
    for_each_index(
        int(planes.size()), nthreads,
        [&](int k) {
            float* into         = planes[size_t(k)].first->data();
            const float* toward = planes[size_t(k)].second->data();
            for (size_t i = 0; i < weight.size(); ++i)
                into[i] = into[i] + weight[i] * (toward[i] - into[i]);
        },
        1);
    fits.resize(1);
}

/// One buffer's local fits, moved out of a candidate's.
inline LocalFits take_local_fits(CandidateFits& fit, size_t buffer)
{
    return {std::move(fit.intercept[buffer]), std::move(fit.slope[buffer]),
            std::move(fit.offset_mean[buffer]), std::move(fit.offset_square[buffer])};
}

// The reduction loses what varies within 2x2 pixels and the guides do not
// explain, most of it where the guides change fast. A fit at full resolution
// in a 3x3 window is a candidate there, chosen per pixel as the windows are
// (measured on Cloud, 200^2, 64 spp: E 0.513 reduced, 0.358 with it, 0.324
// fitted at full resolution; windows of 5x5 and 7x7 gave 0.357 and 0.356 for
// more time; at 400^2 it changes E by under 0.1 %).
constexpr int kDetailRadius = 1;
// Its NL-means patches are 3x3, 6 box-sum adds a pixel against 7x7's 14: in the
// prototype on the same Cloud, E 0.363 with 7x7 patches, 0.364 with 3x3 and
// 5x5.
constexpr int kDetailPatchRadius = 1;

/// Each buffer's estimate of one light (`full`) from the fits on its 2x2
/// reduction, whose guides are `reduced_guides`: the buffer's local fits,
/// blended between the windows, applied at each pixel to the pixel's own
/// guides (apply_local_fits). Empty planes if the host asked to stop. Each
/// buffer's reduced fits are freed once applied, before the next allocation.
inline CandidateFits reduced_estimates(const LightLayers& full,
                                       const std::vector<InterleavedRGB>& reduced_guides,
                                       const CrossRegressionSettings& settings,
                                       int nthreads, Progress& progress)
{
    const int w = full.width, h = full.height;
    std::vector<RGBImage> buffers;
    for (const InterleavedRGB& buffer : full.buffers)
        buffers.push_back(reduce_2x2(buffer, w, h, false));
    const RGBImage variance = reduce_2x2(full.variance, w, h, true);
    LightLayers reduced{
        buffers[0].width, buffers[0].height, {}, variance.view(), reduced_guides};
    for (const RGBImage& buffer : buffers)
        reduced.buffers.push_back(buffer.view());
    std::vector<CandidateFits> windows =
        fit_candidates(reduced, settings, true, nthreads, progress);
    CandidateFits estimates;
    if (windows.empty()) return estimates;
    blend_into_first(windows,
                     second_weight(windows, reduced, kHalfResolutionChoice, nthreads),
                     nthreads);
    for (size_t k = 0; k < buffers.size(); ++k)
        estimates.intercept.push_back(
            apply_local_fits(take_local_fits(windows.front(), k), reduced_guides,
                             full.guides, w, h, nthreads));
    return estimates;
}

/// Filters one light (`full`) on its 2x2 reduction (reduced_estimates). With
/// halves and select=1, a full-resolution fit in a 3x3 window (kDetailRadius)
/// is a second candidate, chosen per pixel where it has the lower estimated
/// error; each candidate keeps an estimate per half, so that its error is
/// estimated against the other half as the windows' are. (One buffer has no
/// such candidate: the reduced estimate's leverage at a full-resolution pixel
/// is not the fit's own, so there is no unbiased estimate to choose by.)
/// Into `out`, interleaved RGB.
inline bool filter_half_resolution(const LightLayers& full,
                                   const std::vector<InterleavedRGB>& reduced_guides,
                                   const CrossRegressionSettings& settings, bool select,
                                   int nthreads, Progress& progress, float* out)
{
    std::vector<CandidateFits> candidates;
    candidates.push_back(
        reduced_estimates(full, reduced_guides, settings, nthreads, progress));
    if (progress.stopped()) return false;
    if (select && full.halves()) {
        CrossRegressionSettings detail_settings = settings;
        detail_settings.radii                   = {kDetailRadius};
        detail_settings.patch_radius            = kDetailPatchRadius;
        std::vector<CandidateFits> detail =
            fit_candidates(full, detail_settings, false, nthreads, progress);
        if (detail.empty()) return false;
        candidates.push_back(std::move(detail.front()));
    }
    write_blended_estimates(
        candidates, second_weight(candidates, full, kFullResolutionChoice, nthreads),
        full, nthreads, out);
    return true;
}

} // namespace gkf
