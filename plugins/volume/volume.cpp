// The volume denoiser: direct and indirect light filtered apart (as SVGF does),
// each by NL-means weights across the two half buffers and a first-order
// regression on gkrender's noise-free single- and multiple-scattering guides
// (as NFOR does with surface features). See docs/denoiser.md.
#include <algorithm>
#include <array>
#include <atomic>
#include <mutex>
#include <utility>

#include "common/plugin_job.h"
#include "cross_regression.h"
#include "reduced_resolution.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSelect, kScale };

constexpr gkd_param_desc kParams[] = {
    param("radius", GKD_PARAM_INT, 10.0, 1.0, 32.0, false,
          "half-width n of the larger window: (2n+1)x(2n+1) pixels (at scale 2, "
          "2(n/2)+1 reduced pixels each way)"),
    param("select", GKD_PARAM_INT, 1.0, 0.0, 1.0, false,
          "1: choose per pixel between windows of n and 3n/5, and at scale 2 also "
          "a 3x3 fit at full resolution; 0: the window of n only"),
    param("scale", GKD_PARAM_INT, 0.0, 0.0, 2.0, false,
          "2: fit on the image reduced 2x2 and apply the fits at full resolution "
          "(1/16 of the work, and a 3x3 fit at full resolution with select=1); "
          "1: fit at full resolution; 0: 2 for images of at least 256 pixels each "
          "way, else 1"),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSelect, "select"));
static_assert(param_at(kParams, kScale, "scale"));

// Inputs, in this order.
enum Input {
    kDirectA,
    kDirectB,
    kDirectVariance,
    kIndirectA,
    kIndirectB,
    kIndirectVariance,
    kGuideDirect,
    kGuideIndirect
};
constexpr gkd_layer_desc kInputs[] = {
    layer("direct_a", 3),     layer("direct_b", 3),       layer("direct_variance", 3),
    layer("indirect_a", 3),   layer("indirect_b", 3),     layer("indirect_variance", 3),
    layer("guide_direct", 3), layer("guide_indirect", 3),
};
enum Output { kDirect, kIndirect };
constexpr gkd_layer_desc kOutputs[] = {layer("direct", 3), layer("indirect", 3)};

/// The layers of one light.
struct LightIO {
    Input a, b, variance;
    Output out;
};
constexpr LightIO kLights[] = {{kDirectA, kDirectB, kDirectVariance, kDirect},
                               {kIndirectA, kIndirectB, kIndirectVariance, kIndirect}};

const char kHelp[] =
    "Denoises the direct and the indirect light separately and returns both;\n"
    "the beauty is their sum. For each, and for each of its two half buffers\n"
    "A and B (the means of disjoint halves of the samples):\n"
    "  weights w(p,q) from NL-means on the OTHER half, 7x7 patches, distances\n"
    "  normalised by that half's variance (Rousselle et al. 2012), k = 1;\n"
    "  a weighted least-squares fit, per colour channel, of this half's values\n"
    "  in the window on the two noise-free guides (single-scattering and\n"
    "  multiple-scattering estimates) centred at p; the fit's value at p.\n"
    "The result is the mean of the two halves' estimates. Because the weights\n"
    "of A come from B, A's noise does not choose its own weights.\n"
    "This is done for two windows, (2n+1)^2 and about (6n/5+1)^2, and per pixel\n"
    "the one with the lower estimated error is kept: the error of A's estimate\n"
    "is measured against B's values less B's variance (and the other way\n"
    "round), averaged over 25x25 pixels; the choice is smoothed over 13x13.\n"
    "With scale=2 (the default from 256x256 up) all of this runs on the layers\n"
    "averaged over 2x2 pixels, with windows of n/2 and the choice smoothed over\n"
    "7x7 reduced pixels, and each pixel's value is predicted from its own\n"
    "guides by the four nearest reduced pixels' fits (as the fast guided filter\n"
    "of He and Sun 2015 applies its local models), averaged with bilinear\n"
    "weights, each over 1 + the pixel's squared distance from the fit's data in\n"
    "guide space (its leverage), so that no fit extrapolates far. With\n"
    "select=1 a fit at full resolution in a 3x3 window is then chosen per pixel\n"
    "where its estimated error is the lower: what varies within 2x2 pixels and\n"
    "the guides do not explain.\n"
    "There is nothing to tune: the bandwidth is in units of the measured\n"
    "variance. The guides come from gkrender (docs/aovs.md).\n"
    "Border: windows and patches are clipped to the image and the fit uses\n"
    "the pixels inside; a window larger than the image is allowed.\n"
    "References: B. Bitterli et al., Nonlinearly weighted first-order regression\n"
    "for denoising Monte Carlo renderings, EGSR 2016; F. Rousselle et al.,\n"
    "Adaptive rendering with non-local means filtering, SIGGRAPH Asia 2012;\n"
    "C. Schied et al., Spatiotemporal variance-guided filtering, HPG 2017.";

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
std::vector<Tile> tiles_of(int width, int height)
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
int clipped_count(int i, int r, int length)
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
std::vector<float> box_blur(const std::vector<float>& in, int w, int h, int r,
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
    InterleavedRGB half_a, half_b, half_variance; // the variance of a half's mean
    std::vector<InterleavedRGB> guides;
    size_t pixels() const { return size_t(width) * size_t(height); }
};

/// One candidate window's fits of both halves: per half the intercepts (the
/// estimates) and, if asked for, per guide the slopes and the regressor's
/// weighted mean and mean square (WindowFit).
struct CandidateFits {
    std::array<Planes3, 2> intercept;
    std::array<std::vector<Planes3>, 2> slope, offset_mean, offset_square;
};

/// Dual-buffer error estimate of one candidate's two half estimates: A's
/// estimate against B's values and B's against A's, less the halves' own
/// variance (an estimate independent of a half's noise), summed over channels.
std::vector<float> estimated_error(const CandidateFits& fit, const LightLayers& in,
                                   int radius, int nthreads)
{
    const Planes3 &of_a = fit.intercept[0], &of_b = fit.intercept[1];
    std::vector<float> e(in.pixels());
    for_each_row(in.height, nthreads, [&](int y) {
        const size_t end = size_t(y + 1) * size_t(in.width);
        for (size_t i = size_t(y) * size_t(in.width); i < end; ++i) {
            float sum = 0;
            for (int c = 0; c < 3; ++c) {
                const float da = of_a.c[c][i] - in.half_b.at(i, c);
                const float db = of_b.c[c][i] - in.half_a.at(i, c);
                sum += 0.5f * (da * da + db * db) - in.half_variance.at(i, c);
            }
            e[i] = sum;
        }
    });
    return box_blur(e, in.width, in.height, radius, nthreads);
}

/// Per pixel, the weight of the second of two candidates: the fraction of
/// its neighbourhood where its estimated error is the lower one. 0 everywhere
/// with one candidate.
std::vector<float> second_weight(const std::vector<CandidateFits>& fits,
                                 const LightLayers& in, ChoiceRadii radii, int nthreads)
{
    if (fits.size() != 2) return std::vector<float>(in.pixels(), 0.0f);
    const std::vector<float> first_error =
        estimated_error(fits[0], in, radii.error, nthreads);
    std::vector<float> second = estimated_error(fits[1], in, radii.error, nthreads);
    for (size_t i = 0; i < second.size(); ++i)
        second[i] = second[i] < first_error[i] ? 1.0f : 0.0f;
    return box_blur(second, in.width, in.height, radii.choice, nthreads);
}

/// Fits both halves, each weighted by the other, for each window radius in
/// `settings` (one pass serves them all), with all of CandidateFits if
/// `whole_fits`, else the intercepts only. Empty if the host asked to stop.
std::vector<CandidateFits> fit_candidates(const LightLayers& in,
                                          const CrossRegressionSettings& settings,
                                          bool whole_fits, int nthreads,
                                          Progress& progress)
{
    const int w = in.width, h = in.height;
    const RegressionSources sources[2] = {
        {in.half_a, in.half_b, in.half_variance, in.guides},
        {in.half_b, in.half_a, in.half_variance, in.guides},
    };
    std::vector<CandidateFits> fits(settings.radii.size());
    std::array<std::vector<WindowFit>, 2> outputs; // per half, one per candidate
    for (CandidateFits& fit : fits)
        for (size_t half = 0; half < 2; ++half) {
            fit.intercept[half] = Planes3(w, h, 0);
            WindowFit out{&fit.intercept[half], {}, {}, {}};
            const std::pair<std::vector<Planes3>*, std::vector<Planes3*>*> per_guide[] = {
                {&fit.slope[half], &out.slopes},
                {&fit.offset_mean[half], &out.offset_mean},
                {&fit.offset_square[half], &out.offset_square}};
            for (const auto& [planes, views] : per_guide) {
                for (size_t j = 0; whole_fits && j < in.guides.size(); ++j)
                    planes->emplace_back(w, h, 0);
                for (Planes3& plane : *planes)
                    views->push_back(&plane);
            }
            outputs[half].push_back(std::move(out));
        }
    const std::vector<Tile> tiles = tiles_of(w, h);
    const int ntiles              = int(tiles.size());
    for_each_index(
        2 * ntiles, nthreads,
        [&](int task) {
            if (progress.stopped()) return;
            const size_t half = size_t(task / ntiles);
            cross_regression_tile_compact(sources[half], w, h,
                                          tiles[size_t(task % ntiles)], settings,
                                          outputs[half]);
            progress.advance();
        },
        1);
    if (progress.stopped()) fits.clear();
    return fits;
}

/// Writes into `out`, interleaved RGB, the first candidate's estimate (the
/// mean of its two halves') blended towards the last one's by `weight`; by
/// rows on `nthreads` threads.
void write_blended_estimates(const std::vector<CandidateFits>& fits,
                             const std::vector<float>& weight, const LightLayers& in,
                             int nthreads, float* out)
{
    auto mean_of_halves = [](const CandidateFits& fit, int c, size_t i) {
        return 0.5f * (fit.intercept[0].c[c][i] + fit.intercept[1].c[c][i]);
    };
    const CandidateFits &first = fits.front(), &last = fits.back();
    for_each_row(in.height, nthreads, [&](int y) {
        const size_t end = size_t(y + 1) * size_t(in.width);
        for (size_t i = size_t(y) * size_t(in.width); i < end; ++i)
            for (int c = 0; c < 3; ++c) {
                const float first_value = mean_of_halves(first, c, i),
                            last_value  = mean_of_halves(last, c, i);
                out[3 * i + size_t(c)] =
                    first_value + weight[i] * (last_value - first_value);
            }
    });
}

/// Filters one light at full resolution into `out` (interleaved RGB): the
/// blended estimates themselves.
bool filter_full_resolution(const LightLayers& in,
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
/// raised the filter's peak by 0.9 GB.
void blend_into_first(std::vector<CandidateFits>& fits, const std::vector<float>& weight,
                      int nthreads)
{
    if (fits.size() < 2) return;
    CandidateFits &first = fits.front(), &last = fits.back();
    std::vector<std::pair<Plane*, const Plane*>> planes; // into, towards
    auto add = [&](Planes3& into, const Planes3& towards) {
        for (int c = 0; c < 3; ++c)
            planes.emplace_back(&into.c[c], &towards.c[c]);
    };
    for (size_t half = 0; half < 2; ++half) {
        add(first.intercept[half], last.intercept[half]);
        for (size_t j = 0; j < first.slope[half].size(); ++j) {
            add(first.slope[half][j], last.slope[half][j]);
            add(first.offset_mean[half][j], last.offset_mean[half][j]);
            add(first.offset_square[half][j], last.offset_square[half][j]);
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

/// One half's local fits, moved out of a candidate's.
LocalFits take_local_fits(CandidateFits& fit, size_t half)
{
    return {std::move(fit.intercept[half]), std::move(fit.slope[half]),
            std::move(fit.offset_mean[half]), std::move(fit.offset_square[half])};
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

/// Each half's estimate of one light (`full`) from the fits on its 2x2
/// reduction, whose guides are `reduced_guides`: the half's local fits,
/// blended between the two windows, applied at each pixel to the pixel's own
/// guides (apply_local_fits). Empty planes if the host asked to stop. Each
/// half's reduced fits are freed once applied, before the next allocation.
CandidateFits reduced_estimates(const LightLayers& full,
                                const std::vector<InterleavedRGB>& reduced_guides,
                                const CrossRegressionSettings& settings, int nthreads,
                                Progress& progress)
{
    const int w = full.width, h = full.height;
    const RGBImage a        = reduce_2x2(full.half_a, w, h, false),
                   b        = reduce_2x2(full.half_b, w, h, false),
                   variance = reduce_2x2(full.half_variance, w, h, true);
    const LightLayers reduced{a.width,  a.height,        a.view(),
                              b.view(), variance.view(), reduced_guides};
    std::vector<CandidateFits> windows =
        fit_candidates(reduced, settings, true, nthreads, progress);
    CandidateFits estimates;
    if (windows.empty()) return estimates;
    blend_into_first(windows,
                     second_weight(windows, reduced, kHalfResolutionChoice, nthreads),
                     nthreads);
    for (size_t half = 0; half < 2; ++half)
        estimates.intercept[half] =
            apply_local_fits(take_local_fits(windows.front(), half), reduced_guides,
                             full.guides, w, h, nthreads);
    return estimates;
}

/// Filters one light (`full`) on its 2x2 reduction (reduced_estimates); with
/// select=1 a full-resolution fit in a 3x3 window (kDetailRadius) is a
/// second candidate, chosen per pixel where it has the lower estimated error.
/// Each candidate keeps an estimate per half, so that its error is estimated
/// against the other half as the windows' are. Into `out`, interleaved RGB.
bool filter_half_resolution(const LightLayers& full,
                            const std::vector<InterleavedRGB>& reduced_guides,
                            const CrossRegressionSettings& settings, bool select,
                            int nthreads, Progress& progress, float* out)
{
    std::vector<CandidateFits> candidates;
    candidates.push_back(
        reduced_estimates(full, reduced_guides, settings, nthreads, progress));
    if (progress.stopped()) return false;
    if (select) {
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

// Below this many pixels each way, scale=0 fits at full resolution. The
// reduction loses what of the light varies within 2x2 pixels and the guides
// do not explain, which matters where the medium spans few pixels: at 200^2
// and 64 spp Cloud's E is 10 % above the full-resolution fit's, at 64^2 and
// 16 spp Smoke's RMS 12 %; at 400^2 E is within -5 % and +4 % of it
// (docs/denoiser.md). Small images are cheap to fit at full resolution.
constexpr int kReduceFromSide = 256;

/// The scale the fits run at: scale=, or for 0 the one for this image size.
int scale_of(const gkd_filter_job* job)
{
    const int scale = int(job->params[kScale]);
    if (scale != 0) return scale;
    return std::min(job->width, job->height) >= kReduceFromSide ? 2 : 1;
}

/// The windows' radii at the fits' resolution, the smaller first (the
/// choice's weight goes from the first candidate to the second).
CrossRegressionSettings settings_of(const gkd_filter_job* job, int scale)
{
    CrossRegressionSettings settings;
    const int radius = std::max(1, int(job->params[kRadius]) / scale);
    settings.radii   = {radius};
    const int small  = std::max(1, (3 * radius + 2) / 5);
    if (job->params[kSelect] != 0 && small < radius)
        settings.radii.insert(settings.radii.begin(), small);
    return settings;
}

int run(const gkd_filter_job* job)
{
    try {
        const int w = job->width, h = job->height, scale = scale_of(job);
        const CrossRegressionSettings settings   = settings_of(job, scale);
        const std::vector<InterleavedRGB> guides = {{input_pixels(job, kGuideDirect)},
                                                    {input_pixels(job, kGuideIndirect)}};
        // At scale 2 the fits run on 2x2 reductions, the guides' made once.
        std::vector<RGBImage> reduced_guides;
        std::vector<InterleavedRGB> reduced_views;
        reduced_guides.reserve(guides.size());
        if (scale == 2)
            for (const InterleavedRGB& guide : guides) {
                reduced_guides.push_back(reduce_2x2(guide, w, h, false));
                reduced_views.push_back(reduced_guides.back().view());
            }
        // Per light and half, a task a tile of each fit.
        const bool select = job->params[kSelect] != 0;
        int tasks         = int(tiles_of(w, h).size());
        if (scale == 2)
            tasks = int(tiles_of((w + 1) / 2, (h + 1) / 2).size()) + (select ? tasks : 0);
        Progress progress(job, 2 * 2 * tasks);
        for (const LightIO& light : kLights) {
            // The variance of a half's mean: twice that of the whole's.
            const LightLayers full{w,
                                   h,
                                   {input_pixels(job, light.a)},
                                   {input_pixels(job, light.b)},
                                   {input_pixels(job, light.variance), 2.0f},
                                   guides};
            float* out = output_pixels(job, light.out);
            const bool done =
                scale == 2 ? filter_half_resolution(full, reduced_views, settings, select,
                                                    job->nthreads, progress, out)
                           : filter_full_resolution(full, settings, job->nthreads,
                                                    progress, out);
            if (!done) return GKD_RUN_CANCELLED;
        }
        return GKD_RUN_OK;
    } catch (const std::exception& e) {
        return fail(job, "volume: %s", e.what());
    }
}

const gkd_filter_plugin kPlugin = describe_plugin(
    "volume",
    "volume denoiser: direct and indirect apart, NL-means weights across half "
    "buffers, regression on noise-free scattering guides",
    kHelp, kParams, kInputs, kOutputs, 0, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
