// Light sources: directional (a delta in direction) and a constant environment.
#pragma once

#include <vector>

#include "geometry.h"

namespace gk {

struct DirectionalLight {
    Vec3 direction; // unit: the way the light travels
    RGB irradiance; // on a plane perpendicular to `direction`
};

/// Constant radiance from every direction. Sampled uniformly over the sphere,
/// which is its exact importance for a constant map.
struct EnvironmentLight {
    RGB radiance{0};
    bool present = false;
};

struct Lights {
    std::vector<DirectionalLight> directional;
    EnvironmentLight environment;
};

} // namespace gk
