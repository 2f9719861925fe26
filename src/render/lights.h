// Light sources: directional (a delta in direction) and the environment, a
// constant radiance or a lat-long map times a scale.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "environment_map.h"
#include "geometry.h"
#include "phase.h"

namespace gk {

struct DirectionalLight {
    Vec3 direction; // unit: the way the light travels
    RGB irradiance; // on a plane perpendicular to `direction`
};

/// Radiance arriving from direction -w (w points away from the scene, the way
/// an escaping ray travels). A constant environment is sampled uniformly over
/// the sphere, its exact importance; a map by its own importance (texels by
/// mean RGB times solid angle).
struct EnvironmentLight {
    RGB radiance{0}; // the constant radiance, or the scale of the map
    bool present = false;
    std::string map_path;                      // scene files: "map", resolved
    std::shared_ptr<const EnvironmentMap> map; // loaded by make_scene

    RGB eval(const Vec3& w) const { return map ? radiance * map->eval(w) : radiance; }
    float pdf(const Vec3& w) const { return map ? map->pdf(w) : kUniformSpherePdf; }
    EnvironmentMap::Sample sample(float u1, float u2) const
    {
        if (map) return map->sample(u1, u2);
        return {sample_uniform_sphere(u1, u2), kUniformSpherePdf};
    }
};

struct Lights {
    std::vector<DirectionalLight> directional;
    EnvironmentLight environment;
};

} // namespace gk
