#include "camera.h"

namespace gk {

PerspectiveCamera::PerspectiveCamera(const CameraDesc& desc)
    : position_(desc.position),
      tan_half_fov_(std::tan(0.5f * desc.fov_degrees * kPi / 180.0f)), width_(desc.width),
      height_(desc.height)
{
    forward_ = (desc.target - desc.position).normalized();
    right_   = (forward_ % desc.up).normalized();
    up_      = right_ % forward_;
}

Ray PerspectiveCamera::generate_ray(float x, float y) const
{
    float shorter = float(std::min(width_, height_));
    float sx      = (2 * x - width_) / shorter * tan_half_fov_;
    float sy      = (height_ - 2 * y) / shorter * tan_half_fov_;
    return Ray{position_, (forward_ + right_ * sx + up_ * sy).normalized()};
}

} // namespace gk
