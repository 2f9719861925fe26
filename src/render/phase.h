// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Henyey-Greenstein phase function. Convention (pbrt's): `wo` points back
// along the incoming path, towards the previous vertex, and `wi` towards the
// next one, so the scattering angle has cos(theta) = -dot(wo, wi); g > 0
// scatters forward.
#pragma once

#include "geometry.h"

namespace gk {

struct PhaseSample {
    Vec3 wi;
    float pdf; // equals the phase value: HG is sampled exactly
};

class HGPhaseFunction {
public:
    explicit HGPhaseFunction(float g = 0) : g_(g) {}
    float g() const { return g_; }

    /// p(cos theta), theta the angle between the incoming and the outgoing
    /// propagation directions.
    float eval_cos(float cos_theta) const
    {
        float denom = 1 + g_ * g_ - 2 * g_ * cos_theta;
        return (1 - g_ * g_) / (4 * kPi * denom * std::sqrt(std::max(denom, 1e-12f)));
    }
    float eval(const Vec3& wo, const Vec3& wi) const { return eval_cos(-(wo ^ wi)); }
    float pdf(const Vec3& wo, const Vec3& wi) const { return eval(wo, wi); }

    /// Inverts the HG CDF in cos theta; u1 = 0 gives backscatter, 1 forward.
    PhaseSample sample(const Vec3& wo, float u1, float u2) const
    {
        float cos_theta;
        if (std::abs(g_) < 1e-3f)
            cos_theta = 2 * u1 - 1;
        else {
            float sq  = (1 - g_ * g_) / (1 - g_ + 2 * g_ * u1);
            cos_theta = std::clamp((1 + g_ * g_ - sq * sq) / (2 * g_), -1.0f, 1.0f);
        }
        float sin_theta = std::sqrt(std::max(0.0f, 1 - cos_theta * cos_theta));
        float phi       = 2 * kPi * u2;
        Vec3 forward    = -wo, s, t;
        make_frame(forward, s, t);
        Vec3 wi = s * (sin_theta * std::cos(phi)) + t * (sin_theta * std::sin(phi)) +
                  forward * cos_theta;
        return {wi, eval_cos(cos_theta)};
    }

private:
    float g_;
};

/// Uniform direction on the unit sphere.
inline Vec3 sample_uniform_sphere(float u1, float u2)
{
    float z   = 1 - 2 * u1;
    float r   = std::sqrt(std::max(0.0f, 1 - z * z));
    float phi = 2 * kPi * u2;
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}
constexpr float kUniformSpherePdf = 1.0f / (4 * kPi);

/// Veach's power heuristic (beta = 2) for two strategies.
inline float power_heuristic(float pdf_a, float pdf_b)
{
    float a = pdf_a * pdf_a, b = pdf_b * pdf_b;
    return a + b > 0 ? a / (a + b) : 0;
}

} // namespace gk
