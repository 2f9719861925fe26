// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "directional_light.h"

namespace gk {

DirectionalLight::DirectionalLight(const Vec3& direction, const RGB& irradiance)
    : direction_(direction.normalized()), irradiance_(irradiance)
{
}

DirectionalLight::DirectionalLight(Keyframes<Vec3> directions, const RGB& irradiance)
    : keys_(std::move(directions)), direction_(keys_.at(0).normalized()),
      irradiance_(irradiance)
{
}

LightSample DirectionalLight::sample_incident(const Vec3&, float, float) const
{
    return {-direction_, irradiance_, 1.0f};
}

std::vector<LightDirection> DirectionalLight::as_directions() const
{
    return {{direction_, irradiance_}};
}

std::shared_ptr<const Light> DirectionalLight::at_frame(double frame) const
{
    if (!keys_.animated()) return std::make_shared<DirectionalLight>(*this);
    return std::make_shared<DirectionalLight>(keys_.at(frame), irradiance_);
}

} // namespace gk
