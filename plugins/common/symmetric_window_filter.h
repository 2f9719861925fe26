// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The window-filter driver for weights that are symmetric, w(x,y) = w(y,x)
// (bilateral, gradient): each unordered pair {x, y} is weighted once and
// added to the sums of both pixels, which halves the exps per pixel.
//
// Every pixel x pairs with the neighbours y = x + d of the forward half
// window (d after 0 in row-major order), and the pixels before it reach x
// through their own forward halves. The sums live in planes of the rows the
// source holds, indexed as it is; bands of rows run in parallel, and the
// order in which a sum receives its terms depends only on the image and the
// radius, never on the thread count, so the result is bitwise the same on
// any number of threads.
#pragma once

#include <cassert>
#include <cstddef>
#include <vector>

#include "window_filter.h"

namespace gkf {

/// sum w and sum w * Lab of every pixel, four planes laid out like the source.
class SumPlanes {
public:
    /// What the hot loop holds by value (see Planes3View).
    struct View {
        float *w, *L, *a, *b;

        /// Adds weight * lab to the sums of the kLanes pixels from index i.
        void add(size_t i, const vfloat& weight, const LabVec& lab) const
        {
            using OIIO::simd::madd;
            (vfloat(w + i) + weight).store(w + i);
            madd(weight, lab.L, vfloat(L + i)).store(L + i);
            madd(weight, lab.a, vfloat(a + i)).store(a + i);
            madd(weight, lab.b, vfloat(b + i)).store(b + i);
        }
        void add(size_t i, const WeightedSum& sum) const
        {
            (vfloat(w + i) + sum.w).store(w + i);
            (vfloat(L + i) + sum.L).store(L + i);
            (vfloat(a + i) + sum.a).store(a + i);
            (vfloat(b + i) + sum.b).store(b + i);
        }
        WeightedSum at(size_t i) const
        {
            return {vfloat(w + i), vfloat(L + i), vfloat(a + i), vfloat(b + i)};
        }
    };

    /// For the rows that `like` holds, indexed as it is.
    SumPlanes(const Planes3& like, int pad)
        : w_(like.stride, like.rows.count(), pad),
          L_(like.stride, like.rows.count(), pad),
          a_(like.stride, like.rows.count(), pad), b_(like.stride, like.rows.count(), pad)
    {
    }
    View view() { return {w_.data(), L_.data(), a_.data(), b_.data()}; }

private:
    Plane w_, L_, a_, b_;
};

/// One offset d of the forward half window.
struct HalfWindowTap {
    int dx, dy;
    ptrdiff_t offset; // d as a plane index difference
    float log2_wd;
};

/// The taps as the hot loops read them: held by value, so that their count
/// is not reloaded from the vector after every store (see Planes3View).
struct TapList {
    const HalfWindowTap* begin;
    size_t count;
};

/// The offsets after 0 in row-major order (dy > 0, or dy = 0 and dx > 0) in
/// planes whose rows are `stride` floats apart, listed column by column:
/// consecutive taps then add into different rows of the sums, so a tap's
/// read-modify-write of 8 sums never overlaps the previous tap's store,
/// which may still sit in the store buffer (a partial overlap would stall
/// the load until the store retires).
inline std::vector<HalfWindowTap> forward_half_window(const SpatialKernel& spatial,
                                                      int stride)
{
    const int r = spatial.radius();
    std::vector<HalfWindowTap> taps;
    for (int dx = -r; dx <= r; ++dx)
        for (int dy = dx > 0 ? 0 : 1; dy <= r; ++dy)
            taps.push_back(
                {dx, dy, ptrdiff_t(dy) * stride + dx, spatial.log2_weight(dx, dy)});
    return taps;
}

namespace detail {

/// Weighs the kLanes pixels from (x0, y) against their forward half windows
/// and adds each pair, and the pixels themselves, to both pixels' sums.
/// (Weighing all taps first and adding them in a second loop frees vector
/// registers, but measured 10-15% slower: the weights' round trip through
/// memory costs more than the spills it saves.)
template <bool Clip, class Kernel>
inline void accumulate_block(const Kernel& kernel, const Planes3& src,
                             const SpatialKernel& spatial, const TapList taps, int x0,
                             int y, const SumPlanes::View sums)
{
    using OIIO::simd::select;
    const size_t c           = src.index(x0, y);
    const Kernel k           = kernel; // by value: see Planes3View
    const Planes3View planes = src.view();
    const auto centre        = k.centre(c);
    const LabVec self        = load_lab(planes, c);
    const int last_row       = src.rows.end - 1 - y; // the last held row, from y

    WeightedSum own; // the x side of every pair, kept in registers
    vfloat w = k.weight(centre, c, self, vfloat(spatial.log2_weight(0, 0)));
    if (Clip) w = select(columns_inside(x0, 0, src.width), w, vfloat::Zero());
    own.add(w, self);
    for (size_t t = 0; t < taps.count; ++t) {
        const HalfWindowTap& tap = taps.begin[t];
        if (tap.dy > last_row) continue;
        const size_t j   = c + tap.offset;
        const LabVec lab = load_lab(planes, j);
        w                = k.weight(centre, j, lab, vfloat(tap.log2_wd));
        if (Clip) w = select(columns_inside(x0, tap.dx, src.width), w, vfloat::Zero());
        own.add(w, lab);
        sums.add(j, w, self);
    }
    sums.add(c, own);
}

} // namespace detail

/// The blocks of kLanes centres whose pairs reach the region. The block at
/// (x0, y) adds to the sums of columns [x0 - r, x0 + kLanes + r) of rows
/// [y, y + r], so it is weighed only if one of those pixels is in the
/// region. A sum receives the same terms in the same order either way (a
/// skipped block only ever added to other pixels' sums), so the region's
/// pixels come out bit for bit as over the whole image.
class CentreBlocks {
public:
    CentreBlocks(const PixelRegion& region, int width, int height, int radius,
                 int nthreads)
        : blocks_((width + kLanes - 1) / kLanes), needed_(size_t(height) * blocks_, 0)
    {
        // reach[y][b]: the region has a pixel in row y within the columns
        // that block b adds to.
        std::vector<unsigned char> reach(size_t(height) * blocks_, 0);
        for_each_row(height, nthreads, [&](int y) {
            for (int b = 0; b < blocks_; ++b)
                reach[size_t(y) * blocks_ + b] =
                    region.any_used(b * kLanes - radius, (b + 1) * kLanes + radius, y);
        });
        for_each_row(height, nthreads, [&](int y) {
            for (int reached = y; reached <= std::min(y + radius, height - 1); ++reached)
                for (int b = 0; b < blocks_; ++b)
                    needed_[size_t(y) * blocks_ + b] |=
                        reach[size_t(reached) * blocks_ + b];
        });
    }
    bool needed(int x0, int y) const
    {
        return needed_[size_t(y) * blocks_ + x0 / kLanes];
    }

private:
    int blocks_;
    std::vector<unsigned char> needed_;
};

/// Rows per band, so that bands two apart never add into the same sum. A
/// band adds into its own rows and the r rows below them, and the spare
/// lanes of a row's last block, reaching r columns further, run on into
/// ceil((kLanes - 1 + r) / width) rows more: one for an image wider than
/// kLanes + r, several for a narrow one (an AVX-512 block is 16 pixels).
inline int symmetric_band_rows(int radius, int width)
{
    return radius + (kLanes - 1 + radius + width - 1) / width;
}

/// The same result as filter_window(kernel, ...), for a symmetric kernel,
/// with half the weight evaluations. Only the blocks of `region` are written.
/// Their sums receive terms from their own rows and the r rows above, from
/// the blocks that CentreBlocks keeps, on the whole image's band grid: the
/// same terms in the same order as for the whole image, bit for bit.
/// `src` holds at least rows_read(region, radius, src.height), and the sums
/// are made for the rows it holds.
template <class Kernel>
void filter_window_symmetric(const Kernel& kernel, const Planes3& src,
                             const SpatialKernel& spatial, float* out, int nthreads,
                             const PixelRegion& region)
{
    const int r                           = spatial.radius();
    const std::vector<HalfWindowTap> half = forward_half_window(spatial, src.stride);
    const TapList taps{half.data(), half.size()};
    const RowRange needed_rows = rows_read(region, r, src.height);
    assert(src.rows.first <= needed_rows.first && needed_rows.end <= src.rows.end);
    (void)needed_rows;
    SumPlanes storage(src, padding_for_radius(r));
    const SumPlanes::View sums = storage.view();
    const CentreBlocks centres(region, src.width, src.height, r, nthreads);

    // Bands two apart never touch the same sum (symmetric_band_rows), so
    // the even bands run in parallel, then the odd ones.
    const int band_rows  = symmetric_band_rows(r, src.width);
    const int first_band = std::max(0, region.y_begin - r) / band_rows;
    const int end_band   = (region.y_end - 1) / band_rows + 1;
    for (int parity = 0; parity < 2; ++parity) {
        // The bands of this parity in [first_band, end_band).
        const int first = first_band + ((first_band % 2) != parity);
        const int count = first < end_band ? (end_band - first + 1) / 2 : 0;
        for_each_index(
            count, nthreads,
            [&](int k) {
                const int y0 = (first + 2 * k) * band_rows;
                const int y1 = std::min(src.height, y0 + band_rows);
                for (int y = y0; y < y1; ++y)
                    for (int x0 = 0; x0 < src.width; x0 += kLanes) {
                        if (!centres.needed(x0, y)) continue;
                        if (block_needs_clipping(x0, r, src.width))
                            detail::accumulate_block<true>(kernel, src, spatial, taps, x0,
                                                           y, sums);
                        else
                            detail::accumulate_block<false>(kernel, src, spatial, taps,
                                                            x0, y, sums);
                    }
            },
            1);
    }
    for_each_row(region.y_end - region.y_begin, nthreads, [&](int row) {
        const int y = region.y_begin + row;
        for (int x0 = 0; x0 < src.width; x0 += kLanes) {
            if (!region.any_used(x0, x0 + kLanes, y)) continue;
            const size_t c = src.index(x0, y);
            write_mean(sums.at(c), load_lab(src.view(), c), src.pixel(x0, y),
                       std::min(kLanes, src.width - x0), out);
        }
    });
}

} // namespace gkf
