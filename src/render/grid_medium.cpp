// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "grid_medium.h"

namespace gk {

bool GridMedium::Sampler::Walk::find_surface(float t0, float t1, float& t_hit,
                                             Vec3& gradient)
{
    const GridMedium& m = s_.m_;
    IndexRay iray(origin_, direction_, t0, t1);
    if (!iray.clip(m.grid_->index_bounds())) return false;
    nanovdb::HDDA<IndexRay> cells(iray, DensityGrid::kCellSize);
    do {
        const SurfaceMask::Cell* cell = m.surface_mask_->cell(cells.voxel());
        if (cell && find_surface_in_cell(*cell, cells.voxel(), cells.time(), cells.next(),
                                         t_hit)) {
            gradient = s_.density_gradient(world_ray_.at(t_hit));
            return true;
        }
    } while (cells.step());
    return false;
}

bool GridMedium::Sampler::Walk::find_surface_in_cell(const SurfaceMask::Cell& cell,
                                                     const nanovdb::Coord& cell_origin,
                                                     float t0, float t1, float& t_hit)
{
    if (!(t1 > t0)) return false;
    nanovdb::HDDA<IndexRay> voxels(IndexRay(origin_, direction_, t0, t1), 1);
    do {
        // The voxel walk restarts at the cell entry, where rounding can place
        // it a voxel outside the cell (far outside for rays grazing a face):
        // the bits there are another cell's, so such voxels are marched.
        const nanovdb::Coord& v = voxels.voxel();
        const bool in_cell = unsigned(v[0] - cell_origin[0]) < DensityGrid::kCellSize &&
                             unsigned(v[1] - cell_origin[1]) < DensityGrid::kCellSize &&
                             unsigned(v[2] - cell_origin[2]) < DensityGrid::kCellSize;
        if ((!in_cell || cell.test(v)) &&
            find_surface_in_voxel(voxels.time(), voxels.next(), t_hit))
            return true;
    } while (voxels.step());
    return false;
}

bool GridMedium::Sampler::Walk::find_surface_in_voxel(float t0, float t1, float& t_hit)
{
    const float threshold = s_.m_.surface_density_;
    // Half a voxel in index space, expressed as world distance along the ray.
    const float half_voxel = 0.5f / direction_.length();
    float below            = t0; // the last point seen below the threshold
    // A chord of a voxel is at most sqrt(3) voxels: t1 is reached by the 4th
    // step. Counting the steps also ends the loop where t + step rounds to t.
    for (int i = 0;; ++i) {
        const float t = i < 4 ? std::min(t0 + float(i) * half_voxel, t1) : t1;
        if (density(t) >= threshold) {
            float lo = below, hi = t;
            for (int k = 0; k < 8; ++k) {
                float mid                             = 0.5f * (lo + hi);
                (density(mid) >= threshold ? hi : lo) = mid;
            }
            t_hit = hi;
            return true;
        }
        if (t >= t1) return false;
        below = t;
    }
}

Vec3 GridMedium::Sampler::density_gradient(const Vec3& p_world)
{
    nanovdb::Vec3f p    = m_.grid_->world_to_index().point(p_world);
    nanovdb::Coord base = nanovdb::Coord::Floor(p);
    nanovdb::Vec3f frac = p - base.asVec3s();
    // Central differences at the eight corners read the voxels base + (i, j, k)
    // with i, j, k in -1..2 and at most one of them outside 0..1: each of
    // those 32 is fetched once, into v[i + 1][j + 1][k + 1].
    float v[4][4][4];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) {
                const int outside = (i % 3 == 0) + (j % 3 == 0) + (k % 3 == 0);
                if (outside <= 1)
                    v[i][j][k] = trilinear_.voxel(base.offsetBy(i - 1, j - 1, k - 1));
            }
    nanovdb::Vec3f index_grad(0.0f);
    for (int corner = 0; corner < 8; ++corner) {
        const int i = 1 + (corner & 1), j = 1 + ((corner >> 1) & 1),
                  k        = 1 + (corner >> 2);
        const float weight = ((corner & 1) ? frac[0] : 1 - frac[0]) *
                             ((corner & 2) ? frac[1] : 1 - frac[1]) *
                             ((corner & 4) ? frac[2] : 1 - frac[2]);
        index_grad += nanovdb::Vec3f(v[i + 1][j][k] - v[i - 1][j][k],
                                     v[i][j + 1][k] - v[i][j - 1][k],
                                     v[i][j][k + 1] - v[i][j][k - 1]) *
                      (0.5f * weight);
    }
    // A gradient is a covector: it maps with the inverse-Jacobian transpose.
    nanovdb::Vec3f world_grad = m_.grid_->nano().map().applyIJTF(index_grad);
    return Vec3(world_grad[0], world_grad[1], world_grad[2]);
}

} // namespace gk
