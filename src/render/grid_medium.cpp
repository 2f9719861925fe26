#include "grid_medium.h"

namespace gk {

bool GridMedium::Sampler::Walk::find_surface(float t0, float t1, float& t_hit,
                                             Vec3& gradient)
{
    const GridMedium& m   = s_.m_;
    const float threshold = m.surface_density_;
    IndexRay iray(origin_, direction_, t0, t1);
    if (!iray.clip(m.grid_->index_bounds())) return false;
    // Half a voxel in index space, expressed as world distance along the ray.
    const float step = 0.5f / direction_.length();
    bool found       = false;
    nanovdb::HDDA<IndexRay> hdda(iray, DensityGrid::kCellSize);
    do {
        if (m.grid_->majorant(hdda.voxel()) < threshold) continue;
        float seg_end = hdda.next(), previous = hdda.time();
        for (float t = hdda.time(); t <= seg_end; t += step) {
            if (density(t) >= threshold) {
                float lo = previous, hi = t;
                for (int i = 0; i < 8; ++i) {
                    float mid                             = 0.5f * (lo + hi);
                    (density(mid) >= threshold ? hi : lo) = mid;
                }
                t_hit = hi;
                found = true;
                break;
            }
            previous = t;
        }
    } while (!found && hdda.step());
    if (found) gradient = s_.density_gradient(world_ray_.at(t_hit));
    return found;
}

float GridMedium::Sampler::central_difference(const nanovdb::Coord& ijk, int axis)
{
    nanovdb::Coord plus = ijk, minus = ijk;
    plus[axis] += 1;
    minus[axis] -= 1;
    return 0.5f * (accessor_.getValue(plus) - accessor_.getValue(minus));
}

Vec3 GridMedium::Sampler::density_gradient(const Vec3& p_world)
{
    const auto& grid    = m_.grid_->nano();
    nanovdb::Vec3f p    = grid.worldToIndexF(to_nano(p_world));
    nanovdb::Coord base = nanovdb::Coord::Floor(p);
    nanovdb::Vec3f frac = p - base.asVec3s();
    nanovdb::Vec3f index_grad(0.0f);
    for (int corner = 0; corner < 8; ++corner) {
        nanovdb::Coord ijk =
            base.offsetBy(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        float weight = ((corner & 1) ? frac[0] : 1 - frac[0]) *
                       ((corner & 2) ? frac[1] : 1 - frac[1]) *
                       ((corner & 4) ? frac[2] : 1 - frac[2]);
        for (int axis = 0; axis < 3; ++axis)
            index_grad[axis] += weight * central_difference(ijk, axis);
    }
    // A gradient is a covector: it maps with the inverse-Jacobian transpose.
    nanovdb::Vec3f world_grad = grid.map().applyIJTF(index_grad);
    return Vec3(world_grad[0], world_grad[1], world_grad[2]);
}

} // namespace gk
