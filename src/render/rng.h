// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Per-sample random streams. Each (pixel, sample) pair gets its own PCG32
// stream derived from the seed, so the image does not depend on how pixels are
// spread over threads. (OIIO's hash functions are not a seeded stream
// generator; pbrt uses PCG for the same reason.)
#pragma once

#include <cstdint>

namespace gk {

/// 64-bit finaliser of MurmurHash3: decorrelates nearby seeds.
inline uint64_t mix_bits(uint64_t v)
{
    v ^= v >> 33;
    v *= 0xff51afd7ed558ccdULL;
    v ^= v >> 33;
    v *= 0xc4ceb9fe1a85ec53ULL;
    v ^= v >> 33;
    return v;
}

/// PCG32 (O'Neill 2014): XSH-RR output on a 64-bit LCG.
class Rng {
public:
    Rng(uint64_t seed, uint64_t stream)
    {
        inc_   = (stream << 1u) | 1u;
        state_ = 0;
        next_u32();
        state_ += seed;
        next_u32();
    }

    /// Stream for sample `sample` of pixel `pixel` under the user's seed.
    static Rng for_sample(uint64_t seed, uint64_t pixel, uint64_t sample)
    {
        return Rng(mix_bits(seed * 0x9e3779b97f4a7c15ULL + pixel),
                   mix_bits(sample + (pixel << 20)));
    }

    uint32_t next_u32()
    {
        uint64_t old        = state_;
        state_              = old * 6364136223846793005ULL + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot        = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
    }

    /// Uniform in [0, 1).
    float uniform() { return float(next_u32() >> 8) * 0x1p-24f; }

private:
    uint64_t state_, inc_;
};

} // namespace gk
