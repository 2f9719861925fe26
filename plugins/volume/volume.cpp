// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The volume denoiser: direct and indirect light filtered apart (as SVGF does),
// and a production renderer's remainder (the background seen through the
// medium), each by NL-means weights and a first-order regression on
// gkrender's noise-free guides (as NFOR does with surface features), from two
// half buffers or from one render. See docs/denoiser.md.
#include <algorithm>
#include <vector>

#include "common/plugin_job.h"
#include "light_filter.h"
#include "noise_estimate.h"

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

// Inputs, in this order. Each light comes as two half buffers with the
// variance of their mean, or as the whole render with its variance, given or
// estimated (noise_estimate.h); the remainder only from a production
// renderer's frame, whose light layers leave out what the camera sees of the
// background through the medium (the host makes it: colour - direct -
// indirect).
enum Input {
    kDirect,
    kDirectA,
    kDirectB,
    kDirectVariance,
    kIndirect,
    kIndirectA,
    kIndirectB,
    kIndirectVariance,
    kRemainder,
    kRemainderA,
    kRemainderB,
    kRemainderVariance,
    kGuideDirect,
    kGuideIndirect,
    kGuideTransmitted
};
constexpr int kOptional            = GKD_LAYER_OPTIONAL;
constexpr gkd_layer_desc kInputs[] = {
    layer("direct", 3, kOptional),
    layer("direct_a", 3, kOptional),
    layer("direct_b", 3, kOptional),
    layer("direct_variance", 3, kOptional),
    layer("indirect", 3, kOptional),
    layer("indirect_a", 3, kOptional),
    layer("indirect_b", 3, kOptional),
    layer("indirect_variance", 3, kOptional),
    layer("remainder", 3, kOptional),
    layer("remainder_a", 3, kOptional),
    layer("remainder_b", 3, kOptional),
    layer("remainder_variance", 3, kOptional),
    layer("guide_direct", 3),
    layer("guide_indirect", 3),
    layer("guide_transmitted", 3, kOptional),
};
enum Output { kDirectOut, kIndirectOut, kRemainderOut };
constexpr gkd_layer_desc kOutputs[] = {layer("direct", 3), layer("indirect", 3),
                                       layer("remainder", 3, kOptional)};

/// The layers of one light.
struct LightIO {
    Input whole, a, b, variance;
    Output out;
};
constexpr LightIO kDirectLight{kDirect, kDirectA, kDirectB, kDirectVariance, kDirectOut};
constexpr LightIO kIndirectLight{kIndirect, kIndirectA, kIndirectB, kIndirectVariance,
                                 kIndirectOut};
constexpr LightIO kRemainderLight{kRemainder, kRemainderA, kRemainderB,
                                  kRemainderVariance, kRemainderOut};

const char kHelp[] =
    "Denoises the direct and the indirect light separately and returns both,\n"
    "and, for a production renderer's frame, the remainder (colour - direct -\n"
    "indirect: the background seen through the medium), which the host makes.\n"
    "Each light comes either as two half buffers A and B (the means of\n"
    "disjoint halves of the samples, with the variance of their mean) or as\n"
    "one render with its variance layer, or with none: then its variance is\n"
    "estimated from the render, as the local mean square of the residual of an\n"
    "unweighted 7x7 fit on the guides, over 3x3 pixels, divided by 1 - the\n"
    "fit's leverage. For each buffer:\n"
    "  weights w(p,q) from NL-means, 7x7 patches, distances normalised by the\n"
    "  variance (Rousselle et al. 2012): for a half, k = 1 on the OTHER half,\n"
    "  so that A's noise does not choose its own weights; for one render,\n"
    "  k = 1.25 on itself;\n"
    "  a weighted least-squares fit, per colour channel, of the buffer's values\n"
    "  in the window on the noise-free guides centred at p; the fit's value at\n"
    "  p. The direct and indirect light are fitted on the single- and\n"
    "  multiple-scattering guides (guide_direct less guide_transmitted where\n"
    "  there is a remainder), the remainder on guide_transmitted.\n"
    "With halves the result is the mean of their estimates.\n"
    "This is done for two windows, (2n+1)^2 and about (6n/5+1)^2, and per pixel\n"
    "the one with the lower estimated error is kept: with halves, the error of\n"
    "A's estimate measured against B's values less B's variance (and the other\n"
    "way round); for one render, Stein's unbiased risk estimate |F - y|^2 - v\n"
    "+ 2 v h, h the fit's leverage at p (Li, Wu and Chuang 2012); averaged\n"
    "over 25x25 pixels; the choice is smoothed over 13x13.\n"
    "With scale=2 (the default from 256x256 up) all of this runs on the layers\n"
    "averaged over 2x2 pixels, with windows of n/2 and the choice smoothed over\n"
    "7x7 reduced pixels, and each pixel's value is predicted from its own\n"
    "guides by the four nearest reduced pixels' fits (as the fast guided filter\n"
    "of He and Sun 2015 applies its local models), averaged with bilinear\n"
    "weights, each over 1 + the pixel's squared distance from the fit's data in\n"
    "guide space (its leverage), so that no fit extrapolates far. With halves\n"
    "and select=1 a fit at full resolution in a 3x3 window is then chosen per\n"
    "pixel where its estimated error is the lower: what varies within 2x2\n"
    "pixels and the guides do not explain.\n"
    "There is nothing to tune: the bandwidth is in units of the variance. The\n"
    "guides come from gkrender (docs/aovs.md).\n"
    "Border: windows and patches are clipped to the image and the fit uses\n"
    "the pixels inside; a window larger than the image is allowed.\n"
    "References: B. Bitterli et al., Nonlinearly weighted first-order regression\n"
    "for denoising Monte Carlo renderings, EGSR 2016; F. Rousselle et al.,\n"
    "Adaptive rendering with non-local means filtering, SIGGRAPH Asia 2012;\n"
    "T.-M. Li, Y.-T. Wu, Y.-Y. Chuang, SURE-based optimization for adaptive\n"
    "sampling and reconstruction, SIGGRAPH Asia 2012; C. Schied et al.,\n"
    "Spatiotemporal variance-guided filtering, HPG 2017.";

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

// One render's weights come from the noisy values they weigh, and its
// variance is often an estimate: a wider bandwidth than the halves' k = 1
// averages more. With the noise estimate's 3x3 window, k = 1.25 was better
// than 1 on the Cycles scenes of bench/interop at 16 spp (docs/denoiser.md);
// the halves keep 1.
constexpr float kOneRenderBandwidth = 1.25f;

/// Whether the job passes `io` as two half buffers with the variance of
/// their mean; else the whole light comes alone.
bool has_halves(const gkd_filter_job* job, const LightIO& io)
{
    return input_pixels(job, io.a) && input_pixels(job, io.b) &&
           input_pixels(job, io.variance);
}

/// The layers of a light the job passes: its halves, or the whole light with
/// its variance, given or estimated into `estimated` (noise_estimate.h).
LightLayers light_layers(const gkd_filter_job* job, const LightIO& io,
                         const std::vector<InterleavedRGB>& guides, RGBImage& estimated)
{
    const int w = job->width, h = job->height;
    const float* variance = input_pixels(job, io.variance);
    if (has_halves(job, io)) // the variance of a half's mean: twice the whole's
        return {w,
                h,
                {{input_pixels(job, io.a)}, {input_pixels(job, io.b)}},
                {variance, 2.0f},
                guides};
    const InterleavedRGB whole{input_pixels(job, io.whole)};
    if (!variance) {
        estimated = estimate_variance(whole, guides, w, h, job->nthreads);
        variance  = estimated.pixels.data();
    }
    return {w, h, {whole}, {variance}, guides};
}

/// The fits' tasks for one light of `buffers` buffers: per buffer, one a tile
/// of each fit.
int light_tasks(int w, int h, int buffers, int scale, bool select)
{
    const int full = int(tiles_of(w, h).size());
    if (scale != 2) return buffers * full;
    const int reduced = int(tiles_of((w + 1) / 2, (h + 1) / 2).size());
    return buffers * (reduced + (select && buffers == 2 ? full : 0));
}

/// Per light, its guides at full resolution and (at scale 2) their 2x2
/// reductions, made once for the lights that share them.
struct GuideSet {
    std::vector<RGBImage> owned; // what the views below do not point into
    std::vector<InterleavedRGB> full, reduced;
};

GuideSet guide_set(std::vector<InterleavedRGB> full, int w, int h, int scale)
{
    GuideSet set;
    set.owned.reserve(full.size());
    if (scale == 2)
        for (const InterleavedRGB& guide : full) {
            set.owned.push_back(reduce_2x2(guide, w, h, false));
            set.reduced.push_back(set.owned.back().view());
        }
    set.full = std::move(full);
    return set;
}

/// guide_direct less guide_transmitted: gkrender's direct light holds the
/// background seen through the medium, a production renderer's does not (it
/// is in their remainder).
RGBImage scattered_direct_guide(const gkd_filter_job* job)
{
    const size_t n      = size_t(job->width) * size_t(job->height) * 3;
    const float* direct = input_pixels(job, kGuideDirect);
    const float* seen   = input_pixels(job, kGuideTransmitted);
    RGBImage out{job->width, job->height, std::vector<float>(n)};
    for (size_t i = 0; i < n; ++i)
        out.pixels[i] = direct[i] - (seen ? seen[i] : 0.0f);
    return out;
}

int run(const gkd_filter_job* job)
{
    try {
        const int w = job->width, h = job->height, scale = scale_of(job);
        const CrossRegressionSettings settings = settings_of(job, scale);
        const bool select                      = job->params[kSelect] != 0;
        // With a remainder, the direct light's guide leaves out the background,
        // and the remainder's guide is what the camera sees of it.
        const bool remainder =
            (input_pixels(job, kRemainder) || has_halves(job, kRemainderLight)) &&
            output_pixels(job, kRemainderOut);
        const RGBImage direct_guide =
            remainder ? scattered_direct_guide(job) : RGBImage{};
        const InterleavedRGB guide_direct =
            remainder ? direct_guide.view()
                      : InterleavedRGB{input_pixels(job, kGuideDirect)};
        const GuideSet scattering =
            guide_set({guide_direct, {input_pixels(job, kGuideIndirect)}}, w, h, scale);
        GuideSet transmitted;
        if (const float* seen = input_pixels(job, kGuideTransmitted))
            transmitted = guide_set({{seen}}, w, h, scale);
        // The lights the job passes, in order, each with its guides.
        std::vector<std::pair<const LightIO*, const GuideSet*>> lights;
        int tasks = 0;
        for (const LightIO* io : {&kDirectLight, &kIndirectLight, &kRemainderLight}) {
            if (io == &kRemainderLight && !remainder) continue;
            if (!has_halves(job, *io) && !input_pixels(job, io->whole))
                return fail(job,
                            "volume: no %s light: give the layer %s, or its half "
                            "buffers %s and %s with %s",
                            kInputs[io->whole].name, kInputs[io->whole].name,
                            kInputs[io->a].name, kInputs[io->b].name,
                            kInputs[io->variance].name);
            lights.emplace_back(io, io == &kRemainderLight ? &transmitted : &scattering);
            tasks += light_tasks(w, h, has_halves(job, *io) ? 2 : 1, scale, select);
        }
        Progress progress(job, std::max(1, tasks));
        for (const auto& [io, guides] : lights) {
            RGBImage estimated_variance;
            const LightLayers light =
                light_layers(job, *io, guides->full, estimated_variance);
            CrossRegressionSettings light_settings = settings;
            if (!light.halves()) light_settings.k = kOneRenderBandwidth;
            float* out = output_pixels(job, io->out);
            const bool done =
                scale == 2
                    ? filter_half_resolution(light, guides->reduced, light_settings,
                                             select, job->nthreads, progress, out)
                    : filter_full_resolution(light, light_settings, job->nthreads,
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
    "volume denoiser: direct, indirect and the background seen through apart, "
    "NL-means weights, regression on noise-free guides; halves or one render",
    kHelp, kParams, kInputs, kOutputs, 0, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
