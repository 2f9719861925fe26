// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The trilateral filter of Garnett et al. (2005): a bilateral filter that
// switches, per pixel pair, from the range kernel to an impulse kernel driven
// by ROAD, the rank-ordered absolute differences that flag outliers.
#include <algorithm>

#include "common/plugin_job.h"
#include "common/window_filter.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSigmaS, kSigmaS2, kSigmaR, kSigmaI, kSigmaJ };

constexpr int kRoadRank = 4; // m: ROAD sums the 4 smallest of 8 differences

constexpr gkd_param_desc kParams[] = {
    radius_param(),
    param("sigma_s", GKD_PARAM_FLOAT, 2.0, 0.0, 64.0, true,
          "spatial sigma of the first pass, in pixels"),
    param("sigma_s2", GKD_PARAM_FLOAT, 2.236, 0.0, 64.0, true,
          "spatial sigma of the second pass, in pixels"),
    param("sigma_r", GKD_PARAM_FLOAT, 20.0, 0.0, 1e6, true,
          "range sigma: Gaussian of the Lab distance Delta E*ab, in L* units"),
    param("sigma_i", GKD_PARAM_FLOAT, 40.0, 0.0, 1e6, true,
          "impulse sigma: Gaussian of ROAD(y), in L* units"),
    param("sigma_j", GKD_PARAM_FLOAT, 50.0, 0.0, 1e6, true,
          "switch sigma: Gaussian of the mean ROAD of x and y, in L* units"),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSigmaS, "sigma_s"));
static_assert(param_at(kParams, kSigmaS2, "sigma_s2"));
static_assert(param_at(kParams, kSigmaR, "sigma_r"));
static_assert(param_at(kParams, kSigmaI, "sigma_i"));
static_assert(param_at(kParams, kSigmaJ, "sigma_j"));

const char kHelp[] =
    "ROAD(x) is the sum of the 4 smallest Lab distances DeltaE from x to its\n"
    "3x3 neighbours (at the border, of the neighbours inside the image).\n"
    "wS = exp(-|x-y|^2 / 2 sigma_s^2), wR = exp(-DeltaE(x,y)^2 / 2 sigma_r^2),\n"
    "wI = exp(-ROAD(y)^2 / 2 sigma_i^2),\n"
    "J = 1 - exp(-((ROAD(x) + ROAD(y)) / 2)^2 / 2 sigma_j^2), and the weight\n"
    "is wS * wR^(1-J) * wI^J. Two passes: sigma_s, then sigma_s2 with ROAD\n"
    "recomputed on the first pass's output.\n"
    "Units: all distances, and so sigma_r, sigma_i and sigma_j, are CIE Lab\n"
    "units (L* 0..100), not Garnett's 0..255 grey levels. The paper ran all\n"
    "four filters in Lab and quotes sigma_i = 40, sigma_j = 50 beside Lab\n"
    "sigmas for the others, so its values were tuned on Lab distances;\n"
    "rescaling them by 255/100 would depart from the settings it measured.\n"
    "sigma_r: section 3 lists only sigma_s, sigma_i and sigma_j; Garnett uses\n"
    "the bilateral's range sigma there, so the default is the bilateral's 20.\n"
    "If every weight of a pixel underflows, the pixel is kept.\n" GKF_BORDER_HELP "\n"
    "Reference: R. Garnett, T. Huegerich, C. Chui, W. He, A universal noise\n"
    "removal algorithm with an impulse detector, IEEE TIP 14(11), 2005.";

/// ROAD_4 of every pixel, over the 3x3 neighbours inside the image.
Plane rank_ordered_differences(const Planes3& lab, int pad)
{
    const int w = lab.width, h = lab.height;
    Plane road(lab.stride, h, pad);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = lab.index(x, y);
            float d[8];
            int n = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int nx = x + dx, ny = y + dy;
                    if ((dx || dy) && nx >= 0 && nx < w && ny >= 0 && ny < h) {
                        const size_t j = lab.index(nx, ny);
                        const float dL = lab.c[0][i] - lab.c[0][j];
                        const float da = lab.c[1][i] - lab.c[1][j];
                        const float db = lab.c[2][i] - lab.c[2][j];
                        d[n++]         = std::sqrt(dL * dL + da * da + db * db);
                    }
                }
            const int m = std::min(kRoadRank, n);
            std::partial_sort(d, d + m, d + n);
            float sum = 0.0f;
            for (int k = 0; k < m; ++k)
                sum += d[k];
            road[i] = sum;
        }
    return road;
}

struct Centre {
    LabVec lab;
    vfloat road;
};

/// wS * wR^(1-J) * wI^J = exp2(log2 wS + (1-J) log2 wR + J log2 wI), two
/// exp2s.
struct TrilateralKernel {
    Planes3View lab;
    const float* road;
    vfloat range_scale;   // log2 wR = DeltaE^2 * range_scale
    vfloat impulse_scale; // log2 wI = ROAD(y)^2 * impulse_scale
    vfloat switch_scale;  // J = 1 - exp2(mean ROAD^2 * switch_scale)

    Centre centre(size_t x) const { return {load_lab(lab, x), vfloat(road + x)}; }
    vfloat weight(const Centre& x, size_t y, const LabVec& lab_y,
                  const vfloat& log2_ws) const
    {
        using namespace OIIO::simd;
        const vfloat road_y  = vfloat(road + y);
        const vfloat mean    = (x.road + road_y) * vfloat(0.5f);
        const vfloat J       = vfloat(1.0f) - weight_exp2(mean * mean * switch_scale);
        const vfloat log2_wR = distance2(x.lab, lab_y) * range_scale;
        const vfloat log2_wI = road_y * road_y * impulse_scale;
        return weight_exp2(log2_ws + madd(J, log2_wI - log2_wR, log2_wR));
    }
};

void trilateral_pass(const Planes3& lab, double sigma_s, const gkd_filter_job& job,
                     int radius, const PixelRegion& region, float* out)
{
    const int pad    = padding_for_radius(radius);
    const Plane road = rank_ordered_differences(lab, pad);
    const SpatialKernel spatial(radius, sigma_s);
    auto scale = [&](int param) {
        return vfloat(float(log2_gaussian_scale(job.params[param])));
    };
    const TrilateralKernel kernel{lab.view(), road.data(), scale(kSigmaR), scale(kSigmaI),
                                  scale(kSigmaJ)};
    filter_window(kernel, lab, spatial, out, job.nthreads, region);
}

int run(const gkd_filter_job* job)
{
    return run_window_filter(job, "trilateral", [job](int radius) {
        const int pad = padding_for_radius(radius);
        const Planes3 noisy =
            deinterleave(input_pixels(job, 0), job->width, job->height, pad,
                         cache_friendly_stride(job->width), job->nthreads);
        // The second pass reads the first's result over its windows, and
        // the impulse detector one pixel beyond them.
        const PixelRegion region = job_region(job);
        trilateral_pass(noisy, job->params[kSigmaS], *job, radius,
                        region.grown(radius + 1, job->width, job->height),
                        output_pixels(job, 0));
        const Planes3 first =
            deinterleave(output_pixels(job, 0), job->width, job->height, pad,
                         cache_friendly_stride(job->width), job->nthreads);
        trilateral_pass(first, job->params[kSigmaS2], *job, radius, region,
                        output_pixels(job, 0));
        return 0;
    });
}

const gkd_filter_plugin kPlugin = describe_plugin(
    "trilateral",
    "trilateral filter with impulse detector (Garnett et al. 2005) on CIE Lab", kHelp,
    kParams, kLabLayer, kLabLayer, GKD_FILTER_MEDIUM_ONLY, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
