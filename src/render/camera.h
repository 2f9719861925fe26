// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A pinhole perspective camera. Pixel (0,0) is the top-left; the field of view
// spans the shorter image axis unless told otherwise (Blender's sensor fit
// "Auto" is the longer one).
#pragma once

#include "geometry.h"

namespace gk {

/// The image axis the field of view spans.
enum class FovAxis { shorter, longer, horizontal, vertical };

struct CameraDesc {
    Vec3 position{0, 0.3f, 3.2f};
    Vec3 target{0, 0, 0};
    Vec3 up{0, 1, 0};
    float fov_degrees = 40;
    FovAxis fov_axis  = FovAxis::shorter;
    int width = 400, height = 400;
};

class PerspectiveCamera {
public:
    explicit PerspectiveCamera(const CameraDesc& desc);

    /// Primary ray through raster position (x, y), in pixels from the top-left
    /// corner of the image (pixel centres at half-integers).
    Ray generate_ray(float x, float y) const;
    /// Where `p` (world space) appears: raster (x, y) as generate_ray takes
    /// them; false when `p` is not in front of the camera.
    bool project(const Vec3& p, float& x, float& y) const
    {
        return project_direction(p - position_, x, y);
    }
    /// Where a point at infinity along `d` appears.
    bool project_direction(const Vec3& d, float& x, float& y) const;
    int width() const { return width_; }
    int height() const { return height_; }
    Vec3 position() const { return position_; }
    /// Unit axes: right and up in the image, forward the view direction.
    Vec3 right() const { return right_; }
    Vec3 up() const { return up_; }
    Vec3 forward() const { return forward_; }
    /// The tangent of half the field of view across the image's width and
    /// across its height.
    float tan_half_width() const { return tan_half_fov_ * width_ / fov_axis_pixels_; }
    float tan_half_height() const { return tan_half_fov_ * height_ / fov_axis_pixels_; }

private:
    Vec3 position_, forward_, right_, up_;
    float tan_half_fov_;
    float fov_axis_pixels_; // the length in pixels of the axis the fov spans
    int width_, height_;
};

} // namespace gk
