// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A heterogeneous medium from a NanoVDB density grid: sigma_t = scale * density.
// Lookups run in the grid's index space; the ray parameter stays in world
// units because the index-space direction is left unnormalised.
#pragma once

#include <nanovdb/util/HDDA.h>
#include <nanovdb/util/Ray.h>

#include "density_grid.h"
#include "medium.h"
#include "surface_mask.h"
#include "trilinear_sampler.h"

namespace gk {

class GridMedium {
public:
    GridMedium(std::shared_ptr<const DensityGrid> grid, float density_scale,
               const RGB& albedo, float g, float surface_density)
        : grid_(std::move(grid)), density_scale_(density_scale), albedo_(albedo),
          phase_(g), surface_density_(surface_density),
          surface_mask_(std::make_shared<SurfaceMask>(grid_, surface_density))
    {
    }

    Box3 bounds() const { return grid_->world_bounds(); }
    const HGPhaseFunction& phase() const { return phase_; }
    RGB albedo() const { return albedo_; }
    const DensityGrid& grid() const { return *grid_; }
    float density_scale() const { return density_scale_; }

    class Sampler {
    public:
        explicit Sampler(const GridMedium& m) : m_(m), trilinear_(m.grid_->nano()) {}

        float density(const Vec3& p_world)
        {
            return trilinear_(m_.grid_->world_to_index().point(p_world));
        }
        float sigma_t(const Vec3& p_world)
        {
            return m_.density_scale_ * density(p_world);
        }

        class Walk;
        /// Lookups along `ray`, mapped to index space once.
        Walk along(const Ray& ray);

        /// World-space gradient: per-voxel central differences, trilinearly
        /// interpolated (paper section 2.3), then mapped to world space.
        Vec3 density_gradient(const Vec3& p_world);

    private:
        friend class Walk;

        const GridMedium& m_;
        TrilinearSampler trilinear_;
    };
    Sampler sampler() const { return Sampler(*this); }

private:
    using IndexRay = nanovdb::Ray<float>;
    std::shared_ptr<const DensityGrid> grid_;
    float density_scale_;
    RGB albedo_;
    HGPhaseFunction phase_;
    float surface_density_;
    std::shared_ptr<const SurfaceMask> surface_mask_;
};

/// One ray in the grid's index space. The direction is left unnormalised so
/// that the ray parameter stays the world distance.
class GridMedium::Sampler::Walk {
public:
    Walk(Sampler& sampler, const Ray& ray)
        : s_(sampler), origin_(sampler.m_.grid_->world_to_index().point(ray.origin)),
          direction_(sampler.m_.grid_->world_to_index().direction(ray.direction)),
          world_ray_(ray)
    {
    }

    float density(float t) { return s_.trilinear_(origin_ + direction_ * t); }
    float sigma_t(float t) { return s_.m_.density_scale_ * density(t); }

    /// Walks the majorant cells along the ray with NanoVDB's HDDA.
    template <typename F>
    bool for_each_majorant(float t0, float t1, F&& f)
    {
        IndexRay iray(origin_, direction_, t0, t1);
        if (!iray.clip(s_.m_.grid_->index_bounds())) return true;
        nanovdb::HDDA<IndexRay> hdda(iray, DensityGrid::kCellSize);
        do {
            float seg_begin = hdda.time(), seg_end = hdda.next();
            DensityGrid::CellBounds cell = s_.m_.grid_->cell_bounds(hdda.voxel());
            MajorantSegment seg{seg_begin, seg_end, s_.m_.density_scale_ * cell.majorant,
                                s_.m_.density_scale_ * cell.minorant};
            if (seg_end > seg_begin && !f(seg)) return false;
        } while (hdda.step());
        return true;
    }

    /// Deterministic search for the first point with density >=
    /// surface_density: walks the majorant cells, then the voxels of those
    /// that can reach it, marches those voxels in half-voxel steps, and
    /// bisects the crossing.
    bool find_surface(float t0, float t1, float& t_hit, Vec3& gradient);

private:
    bool find_surface_in_cell(const SurfaceMask::Cell& cell,
                              const nanovdb::Coord& cell_origin, float t0, float t1,
                              float& t_hit);
    bool find_surface_in_voxel(float t0, float t1, float& t_hit);

    Sampler& s_;
    nanovdb::Vec3f origin_, direction_;
    Ray world_ray_;
};

inline GridMedium::Sampler::Walk GridMedium::Sampler::along(const Ray& ray)
{
    return Walk(*this, ray);
}

} // namespace gk
