// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "sample_sums.h"

namespace gk {

const char* half_name(SampleSums::Halves half)
{
    return half == SampleSums::kEven ? "a" : half == SampleSums::kOdd ? "b" : "both";
}

HalfSums operator+(const HalfSums& a, const HalfSums& b)
{
    HalfSums s = a;
    for (int l = 0; l < HalfSums::kLights; ++l)
        for (int c = 0; c < 3; ++c) {
            s.sum[l][c] += b.sum[l][c];
            s.sum2[l][c] += b.sum2[l][c];
        }
    s.depth_sum += b.depth_sum;
    for (int n = 0; n < 2; ++n) {
        for (int c = 0; c < 2; ++c)
            s.motion_sum[n][c] += b.motion_sum[n][c];
        s.motion_count[n] += b.motion_count[n];
    }
    for (int c = 0; c < 3; ++c) {
        s.position_sum[c] += b.position_sum[c];
        s.gradient_sum[c] += b.gradient_sum[c];
    }
    s.samples += b.samples;
    s.collided += b.collided;
    s.surface_hits += b.surface_hits;
    return s;
}

} // namespace gk
