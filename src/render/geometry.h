// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Vectors, rays and boxes for the renderer. Imath (shipped with OpenEXR) gives
// the vector type, so AOVs go to EXR without conversion.
#pragma once

#include <Imath/ImathBox.h>
#include <Imath/ImathVec.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace gk {

using Vec3 = Imath::V3f; // operator* is component-wise, ^ is dot, % is cross
using RGB  = Imath::V3f; // linear Rec.709 radiance
using Box3 = Imath::Box3f;

constexpr float kPi    = 3.14159265358979323846f;
constexpr float kInfty = std::numeric_limits<float>::infinity();

struct Ray {
    Vec3 origin;
    Vec3 direction; // unit length: t is distance in world units
    Vec3 at(float t) const { return origin + direction * t; }
};

inline float max_component(const RGB& c)
{
    return std::max({c.x, c.y, c.z});
}
inline float luminance(const RGB& c)
{
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

/// Slab test. Returns false when the ray misses; otherwise [t_enter, t_exit]
/// clipped to [0, t_max].
inline bool intersect_box(const Box3& box, const Ray& ray, float t_max, float& t_enter,
                          float& t_exit)
{
    float t0 = 0, t1 = t_max;
    for (int axis = 0; axis < 3; ++axis) {
        float inv  = 1.0f / ray.direction[axis];
        float near = (box.min[axis] - ray.origin[axis]) * inv;
        float far  = (box.max[axis] - ray.origin[axis]) * inv;
        if (near > far) std::swap(near, far);
        // NaN from 0*inf (origin on a slab plane, direction parallel) is
        // ignored by these comparisons, which is the conservative choice.
        t0 = near > t0 ? near : t0;
        t1 = far < t1 ? far : t1;
        if (t0 > t1) return false;
    }
    t_enter = t0;
    t_exit  = t1;
    return true;
}

/// An orthonormal frame around unit `n` (Duff et al. 2017, branchless).
inline void make_frame(const Vec3& n, Vec3& s, Vec3& t)
{
    float sign = std::copysign(1.0f, n.z);
    float a    = -1.0f / (sign + n.z);
    float b    = n.x * n.y * a;
    s          = Vec3(1 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    t          = Vec3(b, sign + n.y * n.y * a, -n.y);
}

} // namespace gk
