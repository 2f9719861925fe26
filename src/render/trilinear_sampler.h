// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Trilinear density lookups in a NanoVDB float grid's index space.
//
// NanoVDB's SampleFromVoxels<Acc, 1, true> gives the same values (this class
// reproduces its arithmetic: the same floats for the same index-space point,
// tested), but it fetches a
// new 2x2x2 stencil with eight ReadAccessor::getValue calls, and those calls
// were 27% of a render's instructions (callgrind). Two thirds of stencils lie
// inside one 8^3 leaf; for them this reads the eight values straight from the
// leaf's value array after a single leaf lookup. The rest look up each leaf
// they span once. Together with floor_to_int: -12% instructions per render.
#pragma once

#include <nanovdb/NanoVDB.h>

namespace gk {

class TrilinearSampler {
public:
    using Accessor = nanovdb::FloatGrid::AccessorType;

    explicit TrilinearSampler(const nanovdb::FloatGrid& grid)
        : accessor_(grid.getAccessor())
    {
    }

    /// The density at index-space point `p` (voxel centres at integers).
    float operator()(const nanovdb::Vec3f& p)
    {
        const nanovdb::Coord ijk{floor_to_int(p[0]), floor_to_int(p[1]),
                                 floor_to_int(p[2])};
        if (ijk != cached_) {
            cached_ = ijk;
            fetch_stencil(ijk);
        }
        const float u = p[0] - float(ijk[0]), v = p[1] - float(ijk[1]),
                    w = p[2] - float(ijk[2]);
        auto lerp     = [](float a, float b, float t) { return a + t * (b - a); };
        return lerp(lerp(lerp(v_[0b000], v_[0b001], w), lerp(v_[0b010], v_[0b011], w), v),
                    lerp(lerp(v_[0b100], v_[0b101], w), lerp(v_[0b110], v_[0b111], w), v),
                    u);
    }

    /// The value of one voxel.
    float voxel(const nanovdb::Coord& ijk) const { return accessor_.getValue(ijk); }

    /// floor(x) for |x| < 2^31. Without SSE4.1 (the baseline x86-64 build)
    /// std::floor is a 15-instruction emulation, 6% of a render (callgrind);
    /// truncation corrected for negative x is three.
    static int32_t floor_to_int(float x)
    {
        const int32_t truncated = int32_t(x);
        return truncated - int32_t(x < float(truncated));
    }

private:
    using Leaf                     = nanovdb::FloatGrid::TreeType::LeafNodeType;
    static constexpr int kLeafMask = Leaf::DIM - 1;

    // v_[(di << 2) | (dj << 1) | dk] is the voxel ijk + (di, dj, dk): the
    // order of a leaf's value array, which is z-fastest.
    static nanovdb::Coord corner(const nanovdb::Coord& ijk, int c)
    {
        return ijk.offsetBy(c >> 2, (c >> 1) & 1, c & 1);
    }

    void fetch_stencil(const nanovdb::Coord& ijk)
    {
        const int i = ijk[0] & kLeafMask, j = ijk[1] & kLeafMask, k = ijk[2] & kLeafMask;
        // Bit 2, 1, 0: the stencil crosses into the next leaf along x, y, z.
        const int crossing =
            (i == kLeafMask) << 2 | (j == kLeafMask) << 1 | int(k == kLeafMask);
        if (crossing) {
            fetch_stencil_across_leaves(ijk, crossing);
            return;
        }
        const Leaf* leaf = accessor_.probeLeaf(ijk);
        if (!leaf) {
            // No leaf: the whole 8^3 block is one tile (or the background).
            const float tile = accessor_.getValue(ijk);
            for (float& value : v_)
                value = tile;
            return;
        }
        constexpr uint32_t dk = 1, dj = Leaf::DIM, di = Leaf::DIM * Leaf::DIM;
        const float* values = leaf->data()->mValues + Leaf::CoordToOffset(ijk);
        for (uint32_t c = 0; c < 8; ++c)
            v_[c] = values[(c >> 2) * di + ((c >> 1) & 1) * dj + (c & 1) * dk];
    }

    // The stencil spans 2, 4 or 8 leaves. Each is looked up once: fetching
    // the corners one by one through the accessor would alternate between
    // leaves and evict its cached leaf at nearly every corner.
    void fetch_stencil_across_leaves(const nanovdb::Coord& ijk, int crossing)
    {
        // Per axis, the offset in a leaf's value array of the stencil's two
        // planes (the second wraps into the next leaf where it crosses).
        constexpr int log2    = Leaf::LOG2DIM;
        const uint32_t x[2]   = {uint32_t(ijk[0] & kLeafMask) << 2 * log2,
                                 uint32_t((ijk[0] + 1) & kLeafMask) << 2 * log2};
        const uint32_t y[2]   = {uint32_t(ijk[1] & kLeafMask) << log2,
                                 uint32_t((ijk[1] + 1) & kLeafMask) << log2};
        const uint32_t z[2]   = {uint32_t(ijk[2] & kLeafMask),
                                 uint32_t((ijk[2] + 1) & kLeafMask)};
        const Leaf* leaves[8] = {}; // by the corner's crossing bits
        for (int c = 0; c < 8; ++c) {
            if ((c & ~crossing) == 0) leaves[c] = accessor_.probeLeaf(corner(ijk, c));
            const Leaf* leaf = leaves[c & crossing];
            v_[c] = leaf ? leaf->data()->mValues[x[c >> 2] | y[(c >> 1) & 1] | z[c & 1]]
                         : accessor_.getValue(corner(ijk, c));
        }
    }

    Accessor accessor_;
    nanovdb::Coord cached_ = nanovdb::Coord::max();
    float v_[8];
};

} // namespace gk
