// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The volumetric path tracer (after Mitsuba 3's volpath and pbrt-v4's
// VolPathIntegrator, specialised to one grey-extinction medium in vacuum).
// Each block of the path loop is a function: free-flight sampling, emitter
// sampling, termination, phase sampling; shadow transmittance is ratio
// tracking (medium.h).
#pragma once

#include "lights/light.h"
#include "medium.h"

namespace gk {

/// What one camera sample brings back.
struct CameraSampleResult {
    RGB direct{0};                  // after exactly one scattering event, or background
    RGB indirect{0};                // after two or more scattering events
    bool collided          = false; // the camera ray scattered in the medium
    float first_collision  = 0;     // distance of that first collision
    bool hit_surface       = false; // AOVs: the deterministic surface probe
    float surface_distance = 0;
    Vec3 surface_gradient{0};
};

struct PathSettings {
    int max_depth           = 1000; // maximum number of scattering events
    bool background_visible = true;
    int rr_start_depth      = 3; // Russian roulette from this many scatterings
    /// False: every light that is not a delta, an environment map too, is
    /// found by phase sampling alone, with no emitter samples. Noisier for a
    /// map; the reference that tests the MIS pair.
    bool environment_nee = true;
};

template <typename MediumT>
class VolPath {
public:
    using Sampler = typename MediumT::Sampler;

    VolPath(const MediumT& medium, const Lights& lights, const PathSettings& settings)
        : medium_(medium), lights_(lights), settings_(settings), bounds_(medium.bounds())
    {
    }

    CameraSampleResult trace(const Ray& camera_ray, Sampler& sampler, Rng& rng) const
    {
        CameraSampleResult result;
        probe_surface(camera_ray, sampler, result);
        Ray ray              = camera_ray;
        RGB beta             = RGB(1); // path throughput
        int depth            = 0;      // scattering events so far
        float last_phase_pdf = 0;
        for (;;) {
            float t_collision;
            if (!sample_free_flight_in_bounds(ray, sampler, rng, t_collision)) {
                add_escaped(ray.direction, depth, beta, last_phase_pdf, result);
                return result;
            }
            if (depth == 0) {
                result.collided        = true;
                result.first_collision = t_collision;
            }
            ++depth;
            beta *= medium_.albedo();
            Vec3 p  = ray.at(t_collision);
            Vec3 wo = -ray.direction;
            // At the depth limit no phase sample follows, so the lights it
            // would find are sampled here, and an emitter sample carries the
            // whole estimate rather than its MIS share.
            bool phase_sample_follows = depth < settings_.max_depth;
            contribution(depth, result) +=
                beta * sample_emitters(p, wo, depth, phase_sample_follows, sampler, rng);
            if (should_terminate(depth, beta, rng)) return result;
            const PhaseSample ps = sample_phase(wo, rng);
            // HG is sampled exactly, so f/pdf = 1 and beta is unchanged.
            last_phase_pdf = ps.pdf;
            ray            = Ray{p, ps.wi};
        }
    }

private:
    static RGB& contribution(int depth, CameraSampleResult& r)
    {
        return depth <= 1 ? r.direct : r.indirect;
    }

public:
    /// Mask, gradient and depth AOVs: deterministic, independent of the
    /// random walk so that they are noise-free. Alone, for --guides-only.
    void probe_surface(const Ray& ray, Sampler& sampler, CameraSampleResult& r) const
    {
        float t0, t1;
        if (intersect_box(bounds_, ray, kInfty, t0, t1))
            r.hit_surface = sampler.along(ray).find_surface(t0, t1, r.surface_distance,
                                                            r.surface_gradient);
        if (r.hit_surface) {
            float len          = r.surface_gradient.length();
            r.surface_gradient = len > 0 ? r.surface_gradient / len : Vec3(0);
        }
    }

private:
    // --- free-flight sampling ---------------------------------------------
    bool sample_free_flight_in_bounds(const Ray& ray, Sampler& sampler, Rng& rng,
                                      float& t_collision) const
    {
        float t0, t1;
        if (!intersect_box(bounds_, ray, kInfty, t0, t1)) return false;
        auto walk = sampler.along(ray);
        return sample_free_flight(walk, t0, t1, rng, t_collision);
    }

    float transmittance(const Vec3& p, const Vec3& w, Sampler& sampler, Rng& rng) const
    {
        Ray shadow{p, w};
        float t0, t1;
        if (!intersect_box(bounds_, shadow, kInfty, t0, t1)) return 1;
        auto walk = sampler.along(shadow);
        return ratio_tracking_transmittance(walk, t0, t1, rng);
    }

    /// A phase sample, its two uniforms drawn in a defined order.
    PhaseSample sample_phase(const Vec3& wo, Rng& rng) const
    {
        const float u1 = rng.uniform(), u2 = rng.uniform();
        return medium_.phase().sample(wo, u1, u2);
    }

    /// Whether scattering event number `depth` takes an emitter sample of
    /// `light`: a delta always; with environment_nee, any other light unless
    /// phase samples find it alone, and that one too at the first event. There it makes
    /// the direct layer, which the paper's filters leave as it is: found by escapes
    /// alone, that layer is noisier (docs/benchmarks.md, Renderer).
    bool emitter_sampled(const Light& light, int depth) const
    {
        if (light.is_delta()) return true;
        return settings_.environment_nee &&
               (!light.found_by_phase_sampling() || depth == 1);
    }

    // --- escape: lights at infinity, MIS-weighted where emitter-sampled ---
    void add_escaped(const Vec3& w, int depth, const RGB& beta, float phase_pdf,
                     CameraSampleResult& r) const
    {
        for (const auto& light : lights_) {
            const RGB le = light->escaped_radiance(w);
            if (depth == 0) {
                if (settings_.background_visible) r.direct += le;
                continue;
            }
            const float weight = emitter_sampled(*light, depth)
                                     ? power_heuristic(phase_pdf, light->pdf_incident(w))
                                     : 1.0f;
            contribution(depth, r) += beta * le * weight;
        }
    }

    // --- emitter sampling (next-event estimation) --------------------------
    /// One sample of every emitter-sampled light; a light that is not a
    /// delta is MIS-weighted against the phase sample that follows, if one
    /// does. Where none follows, the lights that only phase samples find get
    /// one here instead.
    RGB sample_emitters(const Vec3& p, const Vec3& wo, int depth,
                        bool phase_sample_follows, Sampler& sampler, Rng& rng) const
    {
        RGB radiance(0);
        for (const auto& light : lights_) {
            if (emitter_sampled(*light, depth))
                radiance +=
                    emitter_sample(*light, p, wo, phase_sample_follows, sampler, rng);
            else if (!phase_sample_follows)
                radiance += phase_sample_of(*light, p, wo, sampler, rng);
        }
        return radiance;
    }

    /// One sample of `light` with its shadow ray, through the phase function.
    RGB emitter_sample(const Light& light, const Vec3& p, const Vec3& wo,
                       bool phase_sample_follows, Sampler& sampler, Rng& rng) const
    {
        const HGPhaseFunction& phase = medium_.phase();
        const bool delta             = light.is_delta();
        float u1 = 0, u2 = 0;
        if (!delta) u1 = rng.uniform(), u2 = rng.uniform();
        const LightSample s = light.sample_incident(p, u1, u2);
        if (s.pdf <= 0) return RGB(0);
        const float f = phase.eval(wo, s.wi);
        if (f <= 0) return RGB(0);
        const float weight = !delta && phase_sample_follows
                                 ? power_heuristic(s.pdf, phase.pdf(wo, s.wi))
                                 : 1.0f;
        return s.radiance * (f * weight / s.pdf * transmittance(p, s.wi, sampler, rng));
    }

    /// What the phase sample that does not follow would have found of
    /// `light` on leaving the scene: HG is sampled exactly (f / pdf = 1), and
    /// the escape is estimated by ratio tracking.
    RGB phase_sample_of(const Light& light, const Vec3& p, const Vec3& wo,
                        Sampler& sampler, Rng& rng) const
    {
        const PhaseSample ps = sample_phase(wo, rng);
        return light.escaped_radiance(ps.wi) * transmittance(p, ps.wi, sampler, rng);
    }

    // --- termination: depth limit and Russian roulette ---------------------
    bool should_terminate(int depth, RGB& beta, Rng& rng) const
    {
        if (depth >= settings_.max_depth) return true;
        if (depth < settings_.rr_start_depth) return false;
        float survive = std::min(1.0f, max_component(beta));
        if (rng.uniform() >= survive) return true;
        beta /= survive;
        return false;
    }

    const MediumT& medium_;
    const Lights& lights_;
    PathSettings settings_;
    Box3 bounds_;
};

} // namespace gk
