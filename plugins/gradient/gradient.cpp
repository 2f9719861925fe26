// The paper's filter (section 2.3, eq. 1-2): the bilateral filter with the
// gradient kernel wG added to its range kernel.
#include "common/plugin_job.h"
#include "common/window_filter.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSigmaD, kSigmaL, kSigmaG };

const gkd_param_desc kParams[] = {
    radius_param(),
    sigma_d_param(2.0),
    sigma_l_param(10.0),
    {"sigma_g", GKD_PARAM_FLOAT, 3.0, 0.0, 1e6, 1,
     "gradient sigma: Gaussian of (1 - cos theta), theta the angle of the gradients"},
};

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

/// wD * (wL + wG); wG is masked to zero where either pixel has no gradient.
struct GradientKernel {
    const Planes3& lab;
    const Planes3& gradient;   // unit vectors or zero
    const Plane& has_gradient; // 1 or 0
    vfloat range_scale;        // -1 / (2 sigma_l^2)
    vfloat gradient_scale;     // -1 / (2 sigma_g^2)

    Centre centre(size_t x) const
    {
        return {load_lab(lab, x), vfloat(gradient.c[0].data() + x),
                vfloat(gradient.c[1].data() + x), vfloat(gradient.c[2].data() + x),
                vfloat(has_gradient.data() + x)};
    }
    vfloat weight(const Centre& x, size_t y, const LabVec& lab_y,
                  const SpatialTerm& s) const
    {
        using namespace OIIO::simd;
        const vfloat wL  = OIIO::fast_exp(distance2(x.lab, lab_y) * range_scale);
        const vfloat cos = madd(x.gx, vfloat(gradient.c[0].data() + y),
                                madd(x.gy, vfloat(gradient.c[1].data() + y),
                                     x.gz * vfloat(gradient.c[2].data() + y)));
        const vfloat one_minus_cos = vfloat(1.0f) - cos;
        const vfloat wG = OIIO::fast_exp(one_minus_cos * one_minus_cos * gradient_scale) *
                          (x.has_gradient * vfloat(has_gradient.data() + y));
        return vfloat(s.weight) * (wL + wG);
    }
};

Plane gradient_presence(const Planes3& gradient, int pad)
{
    Plane has(gradient.width, gradient.height, pad);
    for (size_t i = 0, n = gradient.size(); i < n; ++i) {
        const float g2 = gradient.c[0][i] * gradient.c[0][i] +
                         gradient.c[1][i] * gradient.c[1][i] +
                         gradient.c[2][i] * gradient.c[2][i];
        has[i] = g2 > 0.5f ? 1.0f : 0.0f; // unit or zero, never in between
    }
    return has;
}

int run(const gkd_filter_job* job)
{
    return run_window_filter(job, "gradient", [job](int radius) {
        if (!job->gradient) return fail(job, "gradient: no gradient layer was passed");
        const int pad     = padding_for_radius(radius);
        const Planes3 lab = deinterleave(job->lab, job->width, job->height, pad);
        const Planes3 gradient =
            deinterleave(job->gradient, job->width, job->height, pad);
        const Plane has = gradient_presence(gradient, pad);
        const SpatialKernel spatial(radius, job->params[kSigmaD]);
        const GradientKernel kernel{lab, gradient, has,
                                    vfloat(minus_half_inv_sq(job->params[kSigmaL])),
                                    vfloat(minus_half_inv_sq(job->params[kSigmaG]))};
        filter_window(kernel, lab, spatial, job->out, job->nthreads);
        return 0;
    });
}

const gkd_filter_plugin kPlugin = describe_plugin(
    "gradient",
    "gradient-kernel bilateral filter for participating media (the paper, eq. 1-2)",
    kHelp, kParams, true, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
