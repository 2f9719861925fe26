// The volume denoiser: direct and indirect light filtered apart (as SVGF does),
// each by NL-means weights across the two half buffers and a first-order
// regression on gkrender's noise-free single- and multiple-scattering guides
// (as NFOR does with surface features). See docs/denoiser.md.
#include <array>
#include <atomic>
#include <mutex>

#include "common/plugin_job.h"
#include "cross_regression.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSelect };

constexpr gkd_param_desc kParams[] = {
    param("radius", GKD_PARAM_INT, 10.0, 1.0, 32.0, false,
          "half-width n of the larger window: (2n+1)x(2n+1) pixels"),
    param("select", GKD_PARAM_INT, 1.0, 0.0, 1.0, false,
          "1: choose per pixel between windows of n and 3n/5; 0: n only"),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSelect, "select"));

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
// 16 spp than a fixed window.)
constexpr int kErrorRadius  = 12;
constexpr int kChoiceRadius = 6;

/// Box mean of radius r along `lines` lines of `length` values each: value i
/// of line l is at l * across + i * along. Clipped at the ends of a line.
void box_lines(const std::vector<float>& in, std::vector<float>& out, int lines,
               int length, size_t across, size_t along, int r)
{
    for (int l = 0; l < lines; ++l)
        for (int i = 0; i < length; ++i) {
            float s      = 0;
            const int lo = std::max(0, i - r), hi = std::min(length - 1, i + r);
            for (int k = lo; k <= hi; ++k)
                s += in[size_t(l) * across + size_t(k) * along];
            out[size_t(l) * across + size_t(i) * along] = s / float(hi - lo + 1);
        }
}

/// Separable box mean of radius r over a w x h plane, clipped at the borders.
std::vector<float> box_blur(const std::vector<float>& in, int w, int h, int r)
{
    std::vector<float> tmp(in.size()), out(in.size());
    box_lines(in, tmp, h, w, size_t(w), 1, r);  // along each row
    box_lines(tmp, out, w, h, 1, size_t(w), r); // along each column
    return out;
}

/// Dual-buffer error estimate of one candidate's two half estimates: A's
/// estimate against B's values and B's against A's, less the halves' own
/// variance (an estimate independent of a half's noise), summed over channels.
std::vector<float> estimated_error(const std::array<Planes3, 2>& estimate,
                                   const InterleavedRGB& half_a,
                                   const InterleavedRGB& half_b,
                                   const InterleavedRGB& half_variance)
{
    const Planes3 &of_a = estimate[0], &of_b = estimate[1];
    std::vector<float> e(of_a.size());
    for (size_t i = 0; i < e.size(); ++i) {
        float sum = 0;
        for (int c = 0; c < 3; ++c) {
            const float da = of_a.c[c][i] - half_b.at(i, c);
            const float db = of_b.c[c][i] - half_a.at(i, c);
            sum += 0.5f * (da * da + db * db) - half_variance.at(i, c);
        }
        e[i] = sum;
    }
    return box_blur(e, of_a.width, of_a.height, kErrorRadius);
}

/// Per pixel, the fraction of its neighbourhood where the larger window's
/// estimated error is the lower one.
std::vector<float> choose_larger(const std::array<Planes3, 2>& small,
                                 const std::array<Planes3, 2>& large,
                                 const InterleavedRGB& half_a,
                                 const InterleavedRGB& half_b,
                                 const InterleavedRGB& half_variance)
{
    const std::vector<float> small_error =
        estimated_error(small, half_a, half_b, half_variance);
    const std::vector<float> large_error =
        estimated_error(large, half_a, half_b, half_variance);
    std::vector<float> larger(small_error.size());
    for (size_t i = 0; i < larger.size(); ++i)
        larger[i] = large_error[i] < small_error[i] ? 1.0f : 0.0f;
    return box_blur(larger, small[0].width, small[0].height, kChoiceRadius);
}

/// Filters one light layer: both halves, each weighted by the other, for
/// each candidate radius in `settings` (one, or the smaller and the larger);
/// per pixel the one with the lower estimated error is kept, blended over the
/// choice's neighbourhood.
bool filter_light(const gkd_filter_job* job, Input a, Input b, Input variance, float* out,
                  const CrossRegressionSettings& settings, Progress& progress)
{
    const int w = job->width, h = job->height;
    const size_t n = size_t(w) * h;
    const InterleavedRGB half_a{input_pixels(job, a)}, half_b{input_pixels(job, b)};
    // The variance of a half's mean: twice that of the whole's.
    const InterleavedRGB half_variance{input_pixels(job, variance), 2.0f};
    const std::vector<InterleavedRGB> guides = {{input_pixels(job, kGuideDirect)},
                                                {input_pixels(job, kGuideIndirect)}};

    const RegressionSources inputs[2] = {
        {half_a, half_b, half_variance, guides},
        {half_b, half_a, half_variance, guides},
    };
    const std::vector<Tile> tiles = tiles_of(w, h);
    const int ntiles              = int(tiles.size());
    const size_t ncand            = settings.radii.size();
    std::vector<std::array<Planes3, 2>> estimate(ncand);
    for (auto& e : estimate)
        e = {Planes3(w, h, 0), Planes3(w, h, 0)};
    // Per half, each candidate's estimate (one pass serves them all).
    std::array<std::vector<Planes3*>, 2> half_estimates;
    for (int half = 0; half < 2; ++half)
        for (auto& e : estimate)
            half_estimates[size_t(half)].push_back(&e[size_t(half)]);
    for_each_index(
        2 * ntiles, job->nthreads,
        [&](int task) {
            if (progress.stopped()) return;
            const int half = task / ntiles;
            cross_regression_tile_compact(inputs[half], w, h,
                                          tiles[size_t(task % ntiles)], settings,
                                          half_estimates[size_t(half)]);
            progress.advance();
        },
        1);
    if (progress.stopped()) return false;
    const std::vector<float> larger =
        ncand == 2
            ? choose_larger(estimate[0], estimate[1], half_a, half_b, half_variance)
            : std::vector<float>(n, 0.0f);
    const std::array<Planes3, 2>& e0 = estimate.front();
    const std::array<Planes3, 2>& e1 = estimate.back();
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            const float small_value = 0.5f * (e0[0].c[c][i] + e0[1].c[c][i]);
            const float large_value = 0.5f * (e1[0].c[c][i] + e1[1].c[c][i]);
            out[3 * i + c] = small_value + larger[i] * (large_value - small_value);
        }
    return true;
}

int run(const gkd_filter_job* job)
{
    try {
        CrossRegressionSettings settings;
        const int radius = int(job->params[kRadius]);
        // Smaller first: the blend weight t goes from the small to the large.
        settings.radii  = {radius};
        const int small = std::max(1, (3 * radius + 2) / 5);
        if (job->params[kSelect] != 0 && small < radius)
            settings.radii.insert(settings.radii.begin(), small);
        const int ntiles = int(tiles_of(job->width, job->height).size());
        Progress progress(job, 2 * 2 * ntiles);
        if (!filter_light(job, kDirectA, kDirectB, kDirectVariance,
                          output_pixels(job, kDirect), settings, progress) ||
            !filter_light(job, kIndirectA, kIndirectB, kIndirectVariance,
                          output_pixels(job, kIndirect), settings, progress))
            return GKD_RUN_CANCELLED;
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
