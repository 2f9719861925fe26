// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The medium interface (after pbrt-v4's base/medium.h) and the generic
// free-flight walker over majorant segments.
//
// A medium type M provides
//   Box3 bounds() const;                       world-space support
//   const HGPhaseFunction& phase() const;
//   RGB albedo() const;                        sigma_s / sigma_t, RGB
//   M::Sampler sampler() const;                per-thread lookup state with
//     float sigma_t(const Vec3& p);            extinction at a world point
//     M::Sampler::Walk along(const Ray&);      lookups along one ray, with
//       float sigma_t(float t);                extinction at ray.at(t)
//       template <class F> bool for_each_majorant(float t0, float t1, F&& f);
//           calls f(MajorantSegment) front to back while f returns true;
//           returns false when f stopped the walk
//       bool find_surface(float t0, float t1, float& t, Vec3& gradient);
//           first point where the density reaches the surface threshold
//
// The walk exists so that a grid maps the ray to index space once instead of
// mapping every lookup point (the per-lookup map was ~5% of a render).
//
// Media are grey in extinction and RGB in albedo, so a single majorant serves
// all three channels and the albedo is applied as path throughput.
#pragma once

#include <limits>

#include <OpenImageIO/fmath.h>

#include "geometry.h"
#include "phase.h"
#include "rng.h"

namespace gk {

struct MajorantSegment {
    float t0, t1;    // world distances along the ray
    float sigma_maj; // upper bound of sigma_t on [t0, t1)
    float sigma_min; // lower bound of sigma_t on [t0, t1)
};

/// t plus an exponential step of mean `mean_free_path`. OIIO's fast_log (max
/// abs error 8e-6) instead of logf, which was 14% of the render in perf; 1 - u
/// is exact for 24-bit uniforms. A step below float precision at t would not
/// move the walk, and a segment could then never end: it takes at least the
/// next float (make_scene bounds the optical depth so that this stays rare).
inline float exponential_step(float t, float mean_free_path, Rng& rng)
{
    const float next = t - OIIO::fast_log(1.0f - rng.uniform()) * mean_free_path;
    return next > t ? next : std::nextafter(t, kInfty);
}

/// Samples tentative collisions with rate sigma_maj along [t_begin, t_end)
/// (pbrt-v4's SampleT_maj). For each, calls `on_collision(t, sigma_t,
/// sigma_maj)`; a false return stops the walk. Returns true when the ray
/// reached t_end without being stopped.
template <typename RayWalk, typename OnCollision>
bool sample_t_maj(RayWalk& walk, float t_begin, float t_end, Rng& rng,
                  OnCollision&& on_collision)
{
    return walk.for_each_majorant(t_begin, t_end, [&](const MajorantSegment& seg) {
        // Empty space: nothing can collide here. (Below FLT_MIN the reciprocal
        // would overflow; such a cell's mean free path exceeds 1e38 anyway.)
        if (!(seg.sigma_maj >= std::numeric_limits<float>::min())) return true;
        // One division per segment, not per collision: each step's distance
        // waits on the previous one, so a divide's latency is on the critical path.
        const float mean_free_path = 1.0f / seg.sigma_maj;
        float t                    = seg.t0;
        for (;;) {
            t = exponential_step(t, mean_free_path, rng);
            if (t >= seg.t1) return true;
            if (!on_collision(t, walk.sigma_t(t), seg.sigma_maj)) return false;
        }
    });
}

/// Delta tracking: distance to the first real collision, or false when the
/// ray leaves [t_begin, t_end) first. Unbiased for any majorant >= sigma_t.
template <typename RayWalk>
bool sample_free_flight(RayWalk& walk, float t_begin, float t_end, Rng& rng,
                        float& t_collision)
{
    bool escaped = sample_t_maj(walk, t_begin, t_end, rng,
                                [&](float t, float sigma_t, float sigma_maj) {
                                    if (rng.uniform() * sigma_maj < sigma_t) {
                                        t_collision = t;
                                        return false;
                                    }
                                    return true;
                                });
    return !escaped;
}

/// Russian roulette on a transmittance estimate once it is small, so long
/// shadow rays through thick media end early but unbiased. False: killed.
inline bool transmittance_survives(float& transmittance, Rng& rng)
{
    if (transmittance >= 0.1f) return true;
    if (rng.uniform() < 0.5f) {
        transmittance = 0;
        return false;
    }
    transmittance *= 2;
    return true;
}

/// Residual ratio tracking (Novak et al. 2014): per segment, the minorant's
/// part of the optical depth is integrated exactly, and ratio tracking runs
/// only on the residual sigma_t - sigma_min against sigma_maj - sigma_min.
/// In smooth, dense regions that cuts both the lookups and the variance; where
/// sigma_min = 0 it is plain ratio tracking. Unbiased for any bounds that hold.
template <typename RayWalk>
float ratio_tracking_transmittance(RayWalk& walk, float t_begin, float t_end, Rng& rng)
{
    float transmittance = 1;
    walk.for_each_majorant(t_begin, t_end, [&](const MajorantSegment& seg) {
        transmittance *= OIIO::fast_exp(-seg.sigma_min * (seg.t1 - seg.t0));
        if (!transmittance_survives(transmittance, rng)) return false;
        const float sigma_residual = seg.sigma_maj - seg.sigma_min;
        // Exact: the cell is homogeneous (or within FLT_MIN of it, as above).
        if (!(sigma_residual >= std::numeric_limits<float>::min())) return true;
        const float inv_residual = 1.0f / sigma_residual; // as in sample_t_maj
        for (float t = seg.t0;;) {
            t = exponential_step(t, inv_residual, rng);
            if (t >= seg.t1) return true;
            transmittance *= 1 - (walk.sigma_t(t) - seg.sigma_min) * inv_residual;
            if (!transmittance_survives(transmittance, rng)) return false;
        }
    });
    return transmittance;
}

} // namespace gk
