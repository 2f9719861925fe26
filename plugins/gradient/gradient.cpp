// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The paper's filter (section 2.3, eq. 1-2): the bilateral filter with the
// gradient kernel wG added to its range kernel.
#include "common/plugin_job.h"
#include "common/symmetric_window_filter.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSigmaD, kSigmaL, kSigmaG };

constexpr gkd_param_desc kParams[] = {
    radius_param(),
    sigma_d_param(2.0),
    sigma_l_param(10.0),
    param(
        "sigma_g", GKD_PARAM_FLOAT, 3.0, 0.0, 1e6, true,
        "gradient sigma: Gaussian of (1 - cos theta), theta the angle of the gradients"),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSigmaD, "sigma_d"));
static_assert(param_at(kParams, kSigmaL, "sigma_l"));
static_assert(param_at(kParams, kSigmaG, "sigma_g"));

const gkd_layer_desc kInputs[] = {layer("indirect_lab", 3), layer("gradient", 3)};

const char kHelp[] =
    "Eq. 2: out(x) = sum wD (wL + wG) Lab(y) / sum wD (wL + wG), with the\n"
    "bilateral wD = exp(-|x-y|^2 / 2 sigma_d^2), wL = exp(-DeltaE^2 / 2 sigma_l^2)\n"
    "and the gradient kernel (eq. 1) wG = exp(-(1 - cos theta)^2 / 2 sigma_g^2),\n"
    "cos theta the dot product of the unit density gradients at x and y.\n"
    "A pixel without a gradient (zero vector, e.g. no medium), at x or at y,\n"
    "contributes wG = 0, so with no gradients at all this is the bilateral.\n"
    "Defaults are the paper's: sigma_d = 2, sigma_l = 10, sigma_g = 3, "
    "13x13.\n" GKF_BORDER_HELP "\n"
    "Reference: the gradient-kernel paper, section 2.3.";

struct Centre {
    LabVec lab;
    vfloat gx, gy, gz, has_gradient;
};

/// wD * (wL + wG) = exp2(log2 wD + log2 wL) + exp2(log2 wD + log2 wG), with
/// wD folded into both exponents; wG is masked to zero where either pixel has
/// no gradient. Symmetric in x and y.
struct GradientKernel {
    Planes3View lab;
    Planes3View gradient;      // unit vectors or zero
    const float* has_gradient; // 1 or 0
    vfloat range_scale;        // log2 wL = DeltaE^2 * range_scale
    vfloat gradient_scale;     // log2 wG = (1 - cos)^2 * gradient_scale

    Centre centre(size_t x) const
    {
        return {load_lab(lab, x), vfloat(gradient.c[0] + x), vfloat(gradient.c[1] + x),
                vfloat(gradient.c[2] + x), vfloat(has_gradient + x)};
    }
    vfloat weight(const Centre& x, size_t y, const LabVec& lab_y,
                  const vfloat& log2_wd) const
    {
        using namespace OIIO::simd;
        const vfloat wDL =
            weight_exp2(madd(distance2(x.lab, lab_y), range_scale, log2_wd));
        const vfloat cos =
            madd(x.gx, vfloat(gradient.c[0] + y),
                 madd(x.gy, vfloat(gradient.c[1] + y), x.gz * vfloat(gradient.c[2] + y)));
        const vfloat one_minus_cos = vfloat(1.0f) - cos;
        const vfloat wDG =
            weight_exp2(madd(one_minus_cos * one_minus_cos, gradient_scale, log2_wd));
        return madd(wDG, x.has_gradient * vfloat(has_gradient + y), wDL);
    }
};

Plane gradient_presence(const Planes3& gradient, int pad, int nthreads)
{
    Plane has(gradient.stride, gradient.rows.count(), pad);
    for_each_row(gradient.rows.count(), nthreads, [&](int row) {
        const size_t first = gradient.index(0, gradient.rows.first + row);
        for (size_t i = first; i < first + gradient.stride; ++i) {
            const float g2 = gradient.c[0][i] * gradient.c[0][i] +
                             gradient.c[1][i] * gradient.c[1][i] +
                             gradient.c[2][i] * gradient.c[2][i];
            has[i] = g2 > 0.5f ? 1.0f : 0.0f; // unit or zero, never in between
        }
    });
    return has;
}

int run(const gkd_filter_job* job)
{
    return run_window_filter(job, "gradient", [job](int radius) {
        if (!input_pixels(job, 1))
            return fail(job, "gradient: no gradient layer was passed");
        const int pad            = padding_for_radius(radius);
        const PixelRegion region = job_region(job);
        const RowRange rows      = rows_read(region, radius, job->height);
        const Planes3 lab =
            deinterleave(input_pixels(job, 0), job->width, job->height, pad,
                         cache_friendly_stride(job->width), job->nthreads, rows);
        const Planes3 gradient =
            deinterleave(input_pixels(job, 1), job->width, job->height, pad,
                         cache_friendly_stride(job->width), job->nthreads, rows);
        const Plane has = gradient_presence(gradient, pad, job->nthreads);
        const SpatialKernel spatial(radius, job->params[kSigmaD]);
        auto scale = [job](int param) {
            return vfloat(float(log2_gaussian_scale(job->params[param])));
        };
        const GradientKernel kernel{lab.view(), gradient.view(), has.data(),
                                    scale(kSigmaL), scale(kSigmaG)};
        filter_window_symmetric(kernel, lab, spatial, output_pixels(job, 0),
                                job->nthreads, region);
        return 0;
    });
}

const gkd_filter_plugin kPlugin = describe_plugin(
    "gradient",
    "gradient-kernel bilateral filter for participating media (the paper, eq. 1-2)",
    kHelp, kParams, kInputs, kLabLayer, GKD_FILTER_MEDIUM_ONLY, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
