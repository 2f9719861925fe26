// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The extended bilateral filter of Xu & Pattanaik (2005): a bilateral filter
// whose range kernel compares the neighbours with a Gaussian-smoothed estimate
// of the centre, so that a Monte Carlo outlier at x does not protect itself.
#include <cmath>

#include "common/bilateral_kernel.h"
#include "common/plugin_job.h"

namespace {

using namespace gkf;

enum Param { kRadius, kSigmaD, kSigmaL, kPreScale };

// The pre-filter sigma is a multiple of sigma_d rather than its own value, so
// that "defaults to sigma_d" holds whatever sigma_d is, without a magic 0
// (every sigma must be > 0).
constexpr gkd_param_desc kParams[] = {
    radius_param(),
    sigma_d_param(3.0),
    sigma_l_param(10.0),
    param("sigma_pre_scale", GKD_PARAM_FLOAT, 1.0, 0.0, 16.0, true,
          "pre-filter Gaussian sigma as a multiple of sigma_d (1 = sigma_d)"),
};
static_assert(param_at(kParams, kRadius, "radius"));
static_assert(param_at(kParams, kSigmaD, "sigma_d"));
static_assert(param_at(kParams, kSigmaL, "sigma_l"));
static_assert(param_at(kParams, kPreScale, "sigma_pre_scale"));

const char kHelp[] =
    "First an estimate I~ = G(sigma_pre) * I, a Gaussian blur of the noisy Lab\n"
    "image with sigma_pre = sigma_pre_scale * sigma_d, truncated at 3 sigma_pre.\n"
    "Then a bilateral filter whose range kernel uses I~ for the centre only:\n"
    "w = exp(-|x-y|^2 / 2 sigma_d^2) * exp(-|I~(x) - I(y)|^2 / 2 sigma_l^2);\n"
    "the neighbours I(y), and the values averaged, stay the noisy input.\n"
    "Defaults are the paper's (section 3): sigma_d = 3, sigma_l = 10, 13x13.\n"
    "If every weight of a pixel underflows (an outlier far from every\n"
    "neighbour and from I~), the pixel is kept.\n" GKF_BORDER_HELP
    " The pre-filter clips and renormalises the same way.\n"
    "Reference: R. Xu, S. N. Pattanaik, A novel Monte Carlo noise reduction\n"
    "operator, IEEE CG&A 25(2), 2005.";

/// exp(-k^2 / 2 sigma^2) for k = -R..R, R = ceil(3 sigma).
std::vector<float> gaussian_taps(double sigma)
{
    const int reach = int(std::ceil(3.0 * sigma));
    std::vector<float> taps;
    for (int k = -reach; k <= reach; ++k)
        taps.push_back(float(std::exp(-k * k / (2.0 * sigma * sigma))));
    return taps;
}

/// One 1D pass: dst[i] = sum_k taps[k] src[i + k*stride] / sum_k taps[k] over
/// the taps whose sample lies inside the line [0, length).
void blur_line(const float* src, float* dst, int length, ptrdiff_t stride,
               const std::vector<float>& taps)
{
    const int reach = int(taps.size() / 2);
    for (int i = 0; i < length; ++i) {
        const int lo = std::max(-reach, -i), hi = std::min(reach, length - 1 - i);
        float sum = 0.0f, norm = 0.0f;
        for (int k = lo; k <= hi; ++k) {
            sum += taps[k + reach] * src[(i + k) * stride];
            norm += taps[k + reach];
        }
        dst[i * stride] = sum / norm;
    }
}

// IBA::convolve(make_kernel("gaussian")) would need an ImageBuf and the whole
// OpenImageIO library in a plugin that otherwise needs only OpenImageIO_Util,
// and it normalises its kernel once for the whole image, whereas this filter's
// contract is the clipped, per-pixel renormalised window at the border. A
// clipped separable blur gives exactly the clipped 2D Gaussian: the clipped
// window is a rectangle, so its weights and their sum both factor into x and y.
Planes3 gaussian_prefilter(const Planes3& src, double sigma, int pad, int nthreads)
{
    const std::vector<float> taps = gaussian_taps(sigma);
    const int w = src.width, h = src.height;
    Planes3 rows(w, h, pad, src.stride), out(w, h, pad, src.stride);
    for (int k = 0; k < 3; ++k) {
        for_each_row(h, nthreads, [&](int y) {
            blur_line(src.c[k].data() + src.index(0, y),
                      rows.c[k].data() + src.index(0, y), w, 1, taps);
        });
        for_each_row(w, nthreads, [&](int x) {
            blur_line(rows.c[k].data() + x, out.c[k].data() + x, h, src.stride, taps);
        });
    }
    return out;
}

int run(const gkd_filter_job* job)
{
    return run_window_filter(job, "extbilateral", [job](int radius) {
        const int pad = padding_for_radius(radius);
        const Planes3 lab =
            deinterleave(input_pixels(job, 0), job->width, job->height, pad,
                         cache_friendly_stride(job->width), job->nthreads);
        const double sigma_d = job->params[kSigmaD];
        const Planes3 estimate =
            gaussian_prefilter(lab, job->params[kPreScale] * sigma_d, pad, job->nthreads);
        const SpatialKernel spatial(radius, sigma_d);
        const BilateralKernel kernel(estimate, job->params[kSigmaL]);
        filter_window(kernel, lab, spatial, output_pixels(job, 0), job->nthreads,
                      job_region(job));
        return 0;
    });
}

const gkd_filter_plugin kPlugin = describe_plugin(
    "extbilateral", "extended bilateral filter (Xu & Pattanaik 2005) on CIE Lab", kHelp,
    kParams, kLabLayer, kLabLayer, GKD_FILTER_MEDIUM_ONLY, run);

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
