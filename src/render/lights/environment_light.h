// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Light from every direction at infinity: a constant radiance, or a lat-long
// map times a scale. A map is sampled by its own importance
// (environment_map.h) and MIS-weighted against the phase samples; a constant
// is found by the phase samples alone after the first scattering event
// (Light::found_by_phase_sampling).
#pragma once

#include "light.h"
#include "render/environment_map.h"

namespace gk {

class EnvironmentLight final : public Light {
public:
    /// `map` may be null: then the radiance is constant.
    explicit EnvironmentLight(const RGB& radiance,
                              std::shared_ptr<const EnvironmentMap> map = nullptr);

    const RGB& scale() const { return radiance_; }
    bool has_map() const { return map_ != nullptr; }

    bool is_delta() const override { return false; }
    bool found_by_phase_sampling() const override { return !map_; }
    LightSample sample_incident(const Vec3& p, float u1, float u2) const override;
    float pdf_incident(const Vec3& wi) const override;
    RGB escaped_radiance(const Vec3& w) const override;
    /// Six beams, one per cube face: the radiance integrated over the face's
    /// solid angle, travelling inwards.
    std::vector<LightDirection> as_directions() const override;
    std::shared_ptr<const Light> at_frame(double frame) const override;

private:
    RGB radiance_; // the constant radiance, or the scale of the map
    std::shared_ptr<const EnvironmentMap> map_;
};

} // namespace gk
