// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Parallel light from one direction (the sun): a delta in direction, found
// only by emitter sampling. Its direction may be keyed over a shot.
#pragma once

#include "light.h"
#include "render/keyframes.h"

namespace gk {

class DirectionalLight final : public Light {
public:
    /// `direction` is the way the light travels (normalised here); the
    /// irradiance is on a plane perpendicular to it.
    DirectionalLight(const Vec3& direction, const RGB& irradiance);
    /// Keyed directions, interpolated linearly and renormalised.
    DirectionalLight(Keyframes<Vec3> directions, const RGB& irradiance);

    const Vec3& direction() const { return direction_; }
    const RGB& irradiance() const { return irradiance_; }

    bool is_delta() const override { return true; }
    LightSample sample_incident(const Vec3& p, float u1, float u2) const override;
    float pdf_incident(const Vec3&) const override { return 0; }
    std::vector<LightDirection> as_directions() const override;
    bool keyed() const override { return keys_.animated(); }
    std::shared_ptr<const Light> at_frame(double frame) const override;

private:
    Keyframes<Vec3> keys_; // empty unless keyed
    Vec3 direction_;
    RGB irradiance_;
};

} // namespace gk
