// The volume denoiser: direct and indirect light filtered apart (as SVGF does),
// each by NL-means weights across the two half buffers and a first-order
// regression on gkrender's noise-free single- and multiple-scattering guides
// (as NFOR does with surface features). See docs/denoiser.md.
#include <atomic>
#include <mutex>

#include "common/plugin_job.h"
#include "cross_regression.h"

namespace {

using namespace gkf;

enum Param { kRadius };

constexpr gkd_param_desc kParams[] = {
    param("radius", GKD_PARAM_INT, 8.0, 1.0, 32.0, false,
          "window half-width n: the regression window is (2n+1)x(2n+1) pixels"),
};
static_assert(param_at(kParams, kRadius, "radius"));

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
    "There is nothing to tune: the bandwidth is in units of the measured\n"
    "variance. The guides come from gkrender (docs/aovs.md).\n" GKF_BORDER_HELP "\n"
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
    bool advance()
    {
        const int done = ++done_;
        std::lock_guard<std::mutex> lock(mutex_);
        if (!stop_ && cancelled(job_, double(done) / total_)) stop_ = true;
        return !stop_;
    }
    bool stopped() const { return stop_; }

private:
    const gkd_filter_job* job_;
    int total_;
    std::atomic<int> done_{0};
    std::mutex mutex_;
    bool stop_ = false;
};

constexpr int kBandRows = 8;

/// Filters one light layer: both halves, each weighted by the other.
bool filter_light(const gkd_filter_job* job, Input a, Input b, Input variance, float* out,
                  const CrossRegressionSettings& settings, Progress& progress)
{
    const int w = job->width, h = job->height;
    const Planes3 half_a  = deinterleave(input_pixels(job, a), w, h, 0);
    const Planes3 half_b  = deinterleave(input_pixels(job, b), w, h, 0);
    Planes3 half_variance = deinterleave(input_pixels(job, variance), w, h, 0);
    for (int c = 0; c < 3; ++c) // of a half's mean: twice that of the whole
        for (size_t i = 0; i < half_variance.size(); ++i)
            half_variance.c[c][i] *= 2;
    const Planes3 guide_direct = deinterleave(input_pixels(job, kGuideDirect), w, h, 0);
    const Planes3 guide_indirect =
        deinterleave(input_pixels(job, kGuideIndirect), w, h, 0);
    const std::vector<Planes3View> guides = {guide_direct.view(), guide_indirect.view()};

    Planes3 estimate[2]              = {Planes3(w, h, 0), Planes3(w, h, 0)};
    const RegressionInputs inputs[2] = {
        {half_a.view(), half_b.view(), half_variance.view(), guides},
        {half_b.view(), half_a.view(), half_variance.view(), guides},
    };
    const int bands = (h + kBandRows - 1) / kBandRows;
    for_each_index(
        2 * bands, job->nthreads,
        [&](int task) {
            if (progress.stopped()) return;
            const int half = task / bands, y0 = (task % bands) * kBandRows;
            cross_regression_band(inputs[half], w, h, y0, std::min(h, y0 + kBandRows),
                                  settings, estimate[half]);
            progress.advance();
        },
        1);
    if (progress.stopped()) return false;
    for (size_t i = 0, n = size_t(w) * h; i < n; ++i)
        for (int c = 0; c < 3; ++c)
            out[3 * i + c] = 0.5f * (estimate[0].c[c][i] + estimate[1].c[c][i]);
    return true;
}

int run(const gkd_filter_job* job)
{
    try {
        CrossRegressionSettings settings;
        settings.radius = int(job->params[kRadius]);
        const int bands = (job->height + kBandRows - 1) / kBandRows;
        Progress progress(job, 2 * 2 * bands);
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
