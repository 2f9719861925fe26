// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The bilateral weight, shared by `bilateral` (centre value = the pixel
// itself) and `extbilateral` (centre value = a pre-filtered estimate).
#pragma once

#include "window_filter.h"

namespace gkf {

/// wD * wL = exp(-|x-y|^2 / 2 sigma_d^2 - |C(x) - Lab(y)|^2 / 2 sigma_l^2),
/// folded into one exp2. C is the image whose value stands for x in the range
/// kernel; the neighbours y are always the noisy input. With C = the input
/// itself the weight is symmetric (filter_window_symmetric applies).
struct BilateralKernel {
    Planes3View centre_values;
    vfloat range_scale; // log2 wL = DeltaE^2 * range_scale

    BilateralKernel(const Planes3& centre_values, double sigma_l)
        : centre_values(centre_values.view()),
          range_scale(float(log2_gaussian_scale(sigma_l)))
    {
    }
    LabVec centre(size_t x) const { return load_lab(centre_values, x); }
    vfloat weight(const LabVec& x, size_t, const LabVec& y, const vfloat& log2_wd) const
    {
        return weight_exp2(OIIO::simd::madd(distance2(x, y), range_scale, log2_wd));
    }
};

} // namespace gkf
