// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "camera.h"

namespace gk {

PerspectiveCamera::PerspectiveCamera(const CameraDesc& desc)
    : position_(desc.position),
      tan_half_fov_(std::tan(0.5f * desc.fov_degrees * kPi / 180.0f)), width_(desc.width),
      height_(desc.height)
{
    const float w = float(desc.width), h = float(desc.height);
    switch (desc.fov_axis) {
    case FovAxis::shorter:
        fov_axis_pixels_ = std::min(w, h);
        break;
    case FovAxis::longer:
        fov_axis_pixels_ = std::max(w, h);
        break;
    case FovAxis::horizontal:
        fov_axis_pixels_ = w;
        break;
    case FovAxis::vertical:
        fov_axis_pixels_ = h;
        break;
    }
    forward_ = (desc.target - desc.position).normalized();
    right_   = (forward_ % desc.up).normalized();
    up_      = right_ % forward_;
}

Ray PerspectiveCamera::generate_ray(float x, float y) const
{
    float sx = (2 * x - width_) / fov_axis_pixels_ * tan_half_fov_;
    float sy = (height_ - 2 * y) / fov_axis_pixels_ * tan_half_fov_;
    return Ray{position_, (forward_ + right_ * sx + up_ * sy).normalized()};
}

bool PerspectiveCamera::project_direction(const Vec3& d, float& x, float& y) const
{
    const float z = d ^ forward_;
    if (!(z > 0)) return false;
    const float sx = (d ^ right_) / z, sy = (d ^ up_) / z;
    x = 0.5f * (sx / tan_half_fov_ * fov_axis_pixels_ + width_);
    y = 0.5f * (height_ - sy / tan_half_fov_ * fov_axis_pixels_);
    return true;
}

} // namespace gk
