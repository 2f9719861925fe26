// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "noise.h"

namespace gk {

namespace {

float fade(float t)
{
    return t * t * t * (t * (t * 6 - 15) + 10);
}

/// Pseudo-random unit-ish gradient for lattice point (x, y, z): one of the 12
/// cube-edge directions, as in improved Perlin noise.
float lattice_dot(int x, int y, int z, float dx, float dy, float dz)
{
    uint64_t h = mix_bits((uint64_t(uint32_t(x)) * 73856093u) ^
                          (uint64_t(uint32_t(y)) * 19349663u) ^
                          (uint64_t(uint32_t(z)) * 83492791u));
    switch (h % 12) {
    case 0:
        return dx + dy;
    case 1:
        return -dx + dy;
    case 2:
        return dx - dy;
    case 3:
        return -dx - dy;
    case 4:
        return dx + dz;
    case 5:
        return -dx + dz;
    case 6:
        return dx - dz;
    case 7:
        return -dx - dz;
    case 8:
        return dy + dz;
    case 9:
        return -dy + dz;
    case 10:
        return dy - dz;
    default:
        return -dy - dz;
    }
}

float lerp(float a, float b, float t)
{
    return a + t * (b - a);
}

} // namespace

float gradient_noise(const Vec3& p)
{
    int x = int(std::floor(p.x)), y = int(std::floor(p.y)), z = int(std::floor(p.z));
    float fx = p.x - x, fy = p.y - y, fz = p.z - z;
    float u = fade(fx), v = fade(fy), w = fade(fz);
    float c[2][2][2];
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
                c[k][j][i] = lattice_dot(x + i, y + j, z + k, fx - i, fy - j, fz - k);
    float x00 = lerp(c[0][0][0], c[0][0][1], u), x10 = lerp(c[0][1][0], c[0][1][1], u);
    float x01 = lerp(c[1][0][0], c[1][0][1], u), x11 = lerp(c[1][1][0], c[1][1][1], u);
    return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

float fbm(const Vec3& p, int octaves, float gain)
{
    float sum = 0, amplitude = 1, norm = 0;
    Vec3 q = p;
    for (int i = 0; i < octaves; ++i) {
        sum += amplitude * gradient_noise(q);
        norm += amplitude;
        amplitude *= gain;
        // Offset each octave so lattice points of octaves do not align.
        q = q * 2.0f + Vec3(17.1f, -3.7f, 9.3f);
    }
    return sum / norm;
}

} // namespace gk
