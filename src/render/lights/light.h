// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The light interface (the shape of pbrt-v4's base/light.h): what the
// integrator and the guides ask of any light. A light type is one file pair
// here plus its parser entry in scene.cpp.
#pragma once

#include <memory>
#include <vector>

#include "render/geometry.h"

namespace gk {

/// One sample of the light arriving at a point.
struct LightSample {
    Vec3 wi{0};      // unit: from the point towards the light
    RGB radiance{0}; // arriving along -wi; for a delta light, its irradiance
    float pdf = 0;   // solid angle; 1 for a delta light; 0: no sample
};

/// Parallel light along one direction, as the deterministic guides use it.
struct LightDirection {
    Vec3 direction; // unit: the way the light travels
    RGB irradiance; // on a plane perpendicular to `direction`
};

class Light {
public:
    virtual ~Light() = default;

    /// A delta light (a direction) is found by emitter sampling alone: no
    /// phase sample can hit it, so its samples carry no MIS weight.
    virtual bool is_delta() const = 0;

    /// A light whose radiance is the same from every direction is found by
    /// the path's phase samples alone, as they leave the scene: phase
    /// sampling is then exact importance sampling of light times phase
    /// function (transmittance aside), and an emitter sample would only add
    /// a shadow ray and the noise of a second strategy. (VolPath still takes
    /// one at the first scattering event, for the direct layer. On the
    /// built-in cloud: about 1.5x the efficiency of emitter + phase sampling
    /// with MIS at every event; docs/benchmarks.md, Renderer.)
    virtual bool found_by_phase_sampling() const { return false; }

    /// Light arriving at `p`, chosen with the uniforms (u1, u2); a delta
    /// light ignores them.
    virtual LightSample sample_incident(const Vec3& p, float u1, float u2) const = 0;

    /// The solid-angle pdf with which sample_incident picks `wi`; 0 for a delta.
    virtual float pdf_incident(const Vec3& wi) const = 0;

    /// Radiance reaching a ray that leaves the scene along `w` (pbrt's Le).
    virtual RGB escaped_radiance(const Vec3& /*w*/) const { return RGB(0); }

    /// The light as a few parallel beams, for the noise-free guides.
    virtual std::vector<LightDirection> as_directions() const = 0;

    /// Whether the light changes over a shot.
    virtual bool keyed() const { return false; }
    /// The light at `frame` of a shot; a light without keys is itself.
    virtual std::shared_ptr<const Light> at_frame(double frame) const = 0;
};

/// Every light of a scene. Shared: the lights never change once made.
using Lights = std::vector<std::shared_ptr<const Light>>;

} // namespace gk
