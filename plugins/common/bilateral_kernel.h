// The bilateral weight, shared by `bilateral` (centre value = the pixel
// itself) and `extbilateral` (centre value = a pre-filtered estimate).
#pragma once

#include "window_filter.h"

namespace gkf {

/// wD * wL = exp(-|x-y|^2 / 2 sigma_d^2 - |C(x) - Lab(y)|^2 / 2 sigma_l^2),
/// folded into one exp. C is the image whose value stands for x in the range
/// kernel; the neighbours y are always the noisy input.
struct BilateralKernel {
    const Planes3& centre_values;
    vfloat range_scale; // -1 / (2 sigma_l^2)

    BilateralKernel(const Planes3& centre_values, double sigma_l)
        : centre_values(centre_values), range_scale(minus_half_inv_sq(sigma_l))
    {
    }
    LabVec centre(size_t x) const { return load_lab(centre_values, x); }
    vfloat weight(const LabVec& x, size_t, const LabVec& y, const SpatialTerm& s) const
    {
        return OIIO::fast_exp(
            OIIO::simd::madd(distance2(x, y), range_scale, vfloat(s.exponent)));
    }
};

} // namespace gkf
