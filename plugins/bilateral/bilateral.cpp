// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The bilateral filter of Tomasi & Manduchi (1998) in CIE Lab: the baseline
// that the paper's gradient kernel improves on.
#include "common/bilateral_kernel.h"
#include "common/plugin_job.h"
#include "common/symmetric_window_filter.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSigmaD, kSigmaL };

constexpr gkd_param_desc kParams[] = {
    radius_param(),
    sigma_d_param(2.0),
    sigma_l_param(20.0),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSigmaD, "sigma_d"));
static_assert(param_at(kParams, kSigmaL, "sigma_l"));

const char kHelp[] =
    "w(x,y) = wD * wL with wD = exp(-|x-y|^2 / 2 sigma_d^2) and\n"
    "wL = exp(-DeltaE(x,y)^2 / 2 sigma_l^2), DeltaE the Euclidean distance of\n"
    "the CIE L*a*b* values (L* in 0..100). Defaults are the paper's (section 3):\n"
    "sigma_d = 2, sigma_l = 20, 13x13 window. A very large sigma_l makes this\n"
    "a normalised Gaussian blur.\n" GKF_BORDER_HELP "\n"
    "Reference: C. Tomasi, R. Manduchi, Bilateral filtering for gray and color\n"
    "images, ICCV 1998.";

int run(const gkd_filter_job* job)
{
    return run_window_filter(job, "bilateral", [job](int radius) {
        const PixelRegion region = job_region(job);
        const Planes3 lab =
            deinterleave(input_pixels(job, 0), job->width, job->height,
                         padding_for_radius(radius), cache_friendly_stride(job->width),
                         job->nthreads, rows_read(region, radius, job->height));
        const SpatialKernel spatial(radius, job->params[kSigmaD]);
        const BilateralKernel kernel(lab, job->params[kSigmaL]);
        filter_window_symmetric(kernel, lab, spatial, output_pixels(job, 0),
                                job->nthreads, region);
        return 0;
    });
}

const gkd_filter_plugin kPlugin =
    describe_plugin("bilateral", "bilateral filter (Tomasi & Manduchi 1998) on CIE Lab",
                    kHelp, kParams, kLabLayer, kLabLayer, GKD_FILTER_MEDIUM_ONLY, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
