// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "environment_light.h"

#include <cmath>

#include "render/phase.h"

namespace gk {

EnvironmentLight::EnvironmentLight(const RGB& radiance,
                                   std::shared_ptr<const EnvironmentMap> map)
    : radiance_(radiance), map_(std::move(map))
{
}

RGB EnvironmentLight::escaped_radiance(const Vec3& w) const
{
    return map_ ? radiance_ * map_->eval(w) : radiance_;
}

float EnvironmentLight::pdf_incident(const Vec3& wi) const
{
    return map_ ? map_->pdf(wi) : kUniformSpherePdf;
}

LightSample EnvironmentLight::sample_incident(const Vec3&, float u1, float u2) const
{
    if (map_) {
        const EnvironmentMap::Sample s = map_->sample(u1, u2);
        return {s.direction, s.pdf > 0 ? escaped_radiance(s.direction) : RGB(0), s.pdf};
    }
    return {sample_uniform_sphere(u1, u2), radiance_, kUniformSpherePdf};
}

std::vector<LightDirection> EnvironmentLight::as_directions() const
{
    // The radiance integrated over each cube face's solid angle, by a
    // Fibonacci lattice of directions (deterministic, nearly uniform).
    RGB face[6]               = {RGB(0), RGB(0), RGB(0), RGB(0), RGB(0), RGB(0)};
    constexpr int kDirections = 4096;
    const float golden        = kPi * (3 - std::sqrt(5.0f));
    for (int i = 0; i < kDirections; ++i) {
        const float z = 1 - (2 * i + 1) / float(kDirections);
        const float r = std::sqrt(std::max(0.0f, 1 - z * z));
        const Vec3 w(r * std::cos(golden * i), r * std::sin(golden * i), z);
        int axis = 0;
        for (int k = 1; k < 3; ++k)
            if (std::abs(w[k]) > std::abs(w[axis])) axis = k;
        face[2 * axis + (w[axis] < 0)] += escaped_radiance(w) * (4 * kPi / kDirections);
    }
    std::vector<LightDirection> out;
    for (int f = 0; f < 6; ++f) {
        Vec3 towards(0);
        towards[f / 2] = (f & 1) ? -1.0f : 1.0f;
        out.push_back({-towards, face[f]}); // light from that face travels inwards
    }
    return out;
}

std::shared_ptr<const Light> EnvironmentLight::at_frame(double) const
{
    return std::make_shared<EnvironmentLight>(*this);
}

} // namespace gk
