// A pinhole perspective camera. Pixel (0,0) is the top-left; the field of view
// spans the shorter image axis.
#pragma once

#include "geometry.h"

namespace gk {

struct CameraDesc {
    Vec3 position{0, 0.3f, 3.2f};
    Vec3 target{0, 0, 0};
    Vec3 up{0, 1, 0};
    float fov_degrees = 40;
    int width = 400, height = 400;
};

class PerspectiveCamera {
public:
    explicit PerspectiveCamera(const CameraDesc& desc);

    /// Primary ray through raster position (x, y), in pixels from the top-left
    /// corner of the image (pixel centres at half-integers).
    Ray generate_ray(float x, float y) const;
    int width() const { return width_; }
    int height() const { return height_; }

private:
    Vec3 position_, forward_, right_, up_;
    float tan_half_fov_;
    int width_, height_;
};

} // namespace gk
