// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Gradient noise and fBm for the procedural scenes. Hand-written because none
// of our dependencies exports a 3D noise function (OIIO's noise lives in its
// texture internals; OpenVDB has none).
#pragma once

#include <cstdint>

#include "geometry.h"
#include "rng.h"

namespace gk {

/// Perlin-style gradient noise in about [-1, 1], C2 (quintic fade).
float gradient_noise(const Vec3& p);

/// Fractal Brownian motion: `octaves` of gradient_noise, each at twice the
/// frequency and `gain` times the amplitude of the previous one.
float fbm(const Vec3& p, int octaves, float gain = 0.5f);

} // namespace gk
