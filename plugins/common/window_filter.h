// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Shared machinery of the window filters: planar (SoA) images, the spatial
// weight table, and one SIMD driver that walks a clipped (2r+1)^2 window.
//
// Each filter supplies only its weight, as a small "kernel" struct:
//
//     struct Kernel {
//         struct Centre { ... };                  // what the weight needs of x
//         Centre centre(size_t x) const;         // 8 centres at plane index x
//         vfloat weight(const Centre& c, size_t y, const LabVec& lab_y,
//                       const vfloat& log2_wd) const;  // log2 of wD(x-y)
//     };
//
// and the driver accumulates sum(w * Lab(y)) / sum(w). Eight horizontally
// adjacent output pixels share every window offset, so the whole inner loop is
// vertical SIMD with no horizontal reductions. Border pixels use the same
// loop: their weights are masked to zero where the neighbour lies outside the
// image (so the window is clipped and the weights renormalise), and the planes
// are padded so that the masked loads stay inside the allocation.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/simd.h>

#include "pixel_region.h"

namespace gkf {

// The widest vectors this module is compiled for: 16 lanes in the x86-64-v4
// (AVX-512) build, 8 otherwise (AVX2 natively in the v3 build, emulated by
// SSE pairs in the baseline).
#if OIIO_SIMD_MAX_SIZE_BYTES >= 64
using vfloat = OIIO::simd::vfloat16;
using vbool  = OIIO::simd::vbool16;
#else
using vfloat = OIIO::simd::vfloat8;
using vbool  = OIIO::simd::vbool8;
#endif
constexpr int kLanes = vfloat::elements;

/// One float channel of an image of `height` rows, `stride` floats apart
/// (the width, or more: see cache_friendly_stride), with at least `pad`
/// spare zero elements before the first and after the last row.
///
/// Each new plane starts at the next of 16 cache-line offsets, in rotation.
/// The filters read the same index of up to ten planes at once, and large
/// allocations all start at the same offset into a page, so without this
/// those ten lines would share one set of an 8-way L1 cache (a 4096-wide
/// image filtered 1.4 times slower per pixel than a 4000-wide one).
class Plane {
public:
    Plane() = default;
    /// Zeroed on OIIO's threads: a vector's zeroing on one thread, with the
    /// first touch of fresh memory, took a fifth of a 2K gradient run.
    Plane(int stride, int height, int pad)
        : size_(size_t(stride) * height + 2 * size_t(pad) + kStaggerFloats),
          storage_(new float[size_]), offset_(pad + next_stagger())
    {
        OIIO::parallel_for_chunked(
            int64_t(0), int64_t(size_), 0, [&](int64_t b, int64_t e) {
                std::fill(storage_.get() + b, storage_.get() + e, 0.0f);
            });
    }
    float* data() { return storage_.get() + offset_; }
    const float* data() const { return storage_.get() + offset_; }
    float& operator[](size_t i) { return data()[i]; }
    float operator[](size_t i) const { return data()[i]; }

private:
    static constexpr int kLineFloats    = 64 / int(sizeof(float));
    static constexpr int kStaggerFloats = 15 * kLineFloats;
    static int next_stagger()
    {
        static std::atomic<unsigned> planes{0};
        return kLineFloats * int(planes.fetch_add(1, std::memory_order_relaxed) % 16);
    }

    size_t size_ = 0;
    std::unique_ptr<float[]> storage_;
    int offset_ = 0; // of the first row in storage_
};

/// Raw pointers to three planes. Kernels and drivers hold their planes
/// this way, by value: OIIO's unaligned stores may alias anything, so a
/// pointer read through a reference would be reloaded after every store.
struct Planes3View {
    const float* c[3];
};

/// Rows [first, end) of an image.
struct RowRange {
    int first = 0, end = 0;
    int count() const { return end - first; }
};

/// The rows a window of `radius` reads for the pixels of `region`, within
/// an image `height` rows tall: the region's rows and `radius` more on each
/// side.
inline RowRange rows_read(const PixelRegion& region, int radius, int height)
{
    return {std::max(0, region.y_begin - radius),
            std::min(height, region.y_end + radius)};
}

/// Three planes (L*, a*, b* or a 3-vector field) of rows `rows` of a
/// width x height image (all of them unless given: a filter that runs for
/// a region holds only the rows it reads). Plane indices run over rows
/// `stride` floats apart, from the first of `rows`; pixel() is the index
/// of the same pixel in an interleaved, unpadded image (the job's buffers).
struct Planes3 {
    int width = 0, height = 0, stride = 0;
    RowRange rows; // the rows the planes hold; index() counts from rows.first
    Plane c[3];

    Planes3() = default;
    Planes3(int w, int h, int pad, int row_stride = 0)
        : Planes3(w, h, pad, row_stride, RowRange{0, h})
    {
    }
    Planes3(int w, int h, int pad, int row_stride, RowRange rows)
        : width(w), height(h), stride(row_stride > 0 ? row_stride : w),
          rows(rows), c{Plane(stride, rows.count(), pad),
                        Plane(stride, rows.count(), pad),
                        Plane(stride, rows.count(), pad)}
    {
    }
    size_t index(int x, int y) const { return size_t(y - rows.first) * stride + x; }
    size_t pixel(int x, int y) const { return size_t(y) * width + x; }
    /// Floats per plane, of the rows held.
    size_t size() const { return size_t(stride) * rows.count(); }
    Planes3View view() const { return {{c[0].data(), c[1].data(), c[2].data()}}; }
};

/// A row stride of at least `width` floats that is an odd number of cache
/// lines. A window reads 2r + 1 rows of several planes at once; rows whose
/// stride is a multiple of 4 kB (a width of 1024, 2048 or 4096 floats) fall
/// into the same few cache sets and evict each other. An odd number
/// of lines is coprime with every power-of-two set count, so consecutive
/// rows land in different sets (a 4096-wide image filtered three times
/// slower per pixel than a 4000-wide one before this).
inline int cache_friendly_stride(int width)
{
    constexpr int kLineFloats = 64 / int(sizeof(float));
    const int lines           = (width + kLineFloats - 1) / kLineFloats;
    return (lines % 2 ? lines : lines + 1) * kLineFloats;
}

/// Padding that lets a block of kLanes pixels read its whole window.
inline int padding_for_radius(int radius)
{
    return radius + kLanes;
}

/// The Lab values of kLanes neighbouring pixels.
struct LabVec {
    vfloat L, a, b;
};

inline LabVec load_lab(const Planes3View& p, size_t i)
{
    return {vfloat(p.c[0] + i), vfloat(p.c[1] + i), vfloat(p.c[2] + i)};
}

/// Squared Euclidean distance, Delta E*ab squared.
inline vfloat distance2(const LabVec& p, const LabVec& q)
{
    const vfloat dL = p.L - q.L, da = p.a - q.a, db = p.b - q.b;
    return OIIO::simd::madd(dL, dL, OIIO::simd::madd(da, da, db * db));
}

/// exp(-d2 / (2 sigma^2)) = exp2(d2 * log2_gaussian_scale(sigma)): log2(e)
/// is folded into the scale so that the filters call exp2 directly.
inline double log2_gaussian_scale(double sigma)
{
    return -0.5 * M_LOG2E / (sigma * sigma);
}

/// 2^x for the exponents of the weights, x <= 0 (every weight is <= 1).
/// x = n + f with n = round(x), so f is in [-1/2, 1/2], and 2^f is the
/// degree-4 polynomial fitted (Remez) to the relative error there:
/// |p(f) / 2^f - 1| <= 2.7e-6 with float Horner rounding, ten times below
/// OIIO's fast_exp (232 ulp = 2.8e-5) at 10 instructions instead of 15,
/// since neither the upper clamp nor the denormal guard is needed here.
/// Below -125 it returns 2^-125 rather than 0, which no weighted mean can
/// tell apart from 0 next to the centre's weight 1.
inline vfloat weight_exp2(const vfloat& x)
{
    using namespace OIIO::simd;
    const vfloat clamped = max(x, vfloat(-125.0f));
    // Adding 1.5 * 2^23 rounds to an integer and leaves n in the low bits.
    const vfloat shifter(12582912.0f);
    const vfloat rounded = clamped + shifter;
    const vfloat f       = clamped - (rounded - shifter);
    vfloat p             = madd(f, vfloat(9.570102207e-03f), vfloat(5.591785908e-02f));
    p                    = madd(f, p, vfloat(2.402474433e-01f));
    p                    = madd(f, p, vfloat(6.931217909e-01f));
    p                    = madd(f, p, vfloat(9.999992847e-01f));
    // 2^n: add n to the exponent field (p is in [0.7, 1.5], n >= -125).
    return bitcast_to_float(bitcast_to_int(p) + (bitcast_to_int(rounded) << 23));
}

/// The domain kernel wD = exp(-|X-Y|^2 / 2 sigma^2) of every offset of a
/// (2r+1)^2 window, computed once per run, as log2(wD): the filters fold it
/// into the exponent of their own exp2, wD * wL = exp2(log2 wD + log2 wL),
/// which saves a multiply per tap.
class SpatialKernel {
public:
    SpatialKernel(int radius, double sigma) : radius_(radius), side_(2 * radius + 1)
    {
        log2_weights_.reserve(size_t(side_) * side_);
        for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx)
                log2_weights_.push_back(
                    float(double(dx * dx + dy * dy) * log2_gaussian_scale(sigma)));
    }
    int radius() const { return radius_; }
    float log2_weight(int dx, int dy) const
    {
        return log2_weights_[size_t(dy + radius_) * side_ + (dx + radius_)];
    }

private:
    int radius_, side_;
    std::vector<float> log2_weights_;
};

/// How many indices a task takes so that each of `nthreads` threads (0 = all
/// of OIIO's pool) gets about four tasks; all of them from a pool worker,
/// where OIIO runs the loop on that thread alone. OIIO's own choice, with the
/// paropt(nthreads) passed below, makes tasks of at least 1024 indices, which
/// ran the row loops of a 400² image on one thread.
/// (The host's src/common/parallel_chunks.h makes the same choice; a plugin
/// links none of the host's code.)
inline int balanced_chunk(int count, int nthreads)
{
    if (OIIO::default_thread_pool()->is_worker()) return std::max(1, count);
    // The pool's workers and the calling thread.
    const int threads = nthreads > 0 ? nthreads : OIIO::default_thread_pool()->size() + 1;
    const int64_t tasks = 4 * int64_t(threads);
    return int(std::max<int64_t>(1, (int64_t(count) + tasks - 1) / tasks));
}

/// Runs `fn(i)` for every i in [0, count) on `nthreads` threads (0 = all),
/// in chunks of `chunk` indices (0 = balanced_chunk's).
template <class Fn>
void for_each_index(int count, int nthreads, const Fn& fn, int chunk = 0)
{
    OIIO::parallel_for_chunked(
        0, count, chunk > 0 ? chunk : balanced_chunk(count, nthreads),
        [&](int64_t i0, int64_t i1) {
            for (int64_t i = i0; i < i1; ++i)
                fn(int(i));
        },
        OIIO::paropt(nthreads));
}

/// Runs `row_fn(y)` for every row, on `nthreads` threads (0 = all).
template <class RowFn>
void for_each_row(int height, int nthreads, const RowFn& row_fn)
{
    for_each_index(height, nthreads, row_fn);
}

/// Planes of rows `rows` of an interleaved 3-channel image, rows `stride`
/// floats apart (the window filters pass cache_friendly_stride), made by
/// rows on `nthreads` threads (at 2K a serial copy of a plugin's inputs
/// took as long as a tenth of its filtering).
inline Planes3 deinterleave(const float* pixels, int width, int height, int pad,
                            int stride, int nthreads, RowRange rows)
{
    Planes3 planes(width, height, pad, stride, rows);
    for_each_row(rows.count(), nthreads, [&](int i) {
        const int y = rows.first + i;
        for (int k = 0; k < 3; ++k) {
            float* row = planes.c[k].data() + planes.index(0, y);
            for (int x = 0; x < width; ++x)
                row[x] = pixels[3 * planes.pixel(x, y) + k];
        }
    });
    return planes;
}

/// All the rows of the image.
inline Planes3 deinterleave(const float* pixels, int width, int height, int pad,
                            int stride, int nthreads)
{
    return deinterleave(pixels, width, height, pad, stride, nthreads,
                        RowRange{0, height});
}

/// sum w and sum w * Lab(y) of kLanes pixels.
struct WeightedSum {
    vfloat w = vfloat::Zero(), L = vfloat::Zero(), a = vfloat::Zero(), b = vfloat::Zero();

    void add(const vfloat& weight, const LabVec& lab)
    {
        using OIIO::simd::madd;
        w += weight;
        L = madd(weight, lab.L, L);
        a = madd(weight, lab.a, a);
        b = madd(weight, lab.b, b);
    }
};

/// Writes sum w Lab / sum w of `lanes` pixels from pixel index c to the
/// interleaved `out`. Every weight can underflow only when the centre itself
/// has weight ~0 (possible for the extended and trilateral filters); the
/// pixel keeps its own value `self` then.
inline void write_mean(const WeightedSum& sum, const LabVec& self, size_t c, int lanes,
                       float* out)
{
    using namespace OIIO::simd;
    const vbool usable = sum.w > vfloat::Zero();
    const vfloat inv   = select(usable, vfloat(1.0f) / sum.w, vfloat::Zero());
    float L[kLanes], a[kLanes], b[kLanes];
    select(usable, sum.L * inv, self.L).store(L);
    select(usable, sum.a * inv, self.a).store(a);
    select(usable, sum.b * inv, self.b).store(b);
    for (int i = 0; i < lanes; ++i) {
        out[3 * (c + i) + 0] = L[i];
        out[3 * (c + i) + 1] = a[i];
        out[3 * (c + i) + 2] = b[i];
    }
}

/// The lanes of the block at column x0 whose neighbour at column offset dx
/// lies inside the image (and which are inside the image themselves).
inline vbool columns_inside(int x0, int dx, int width)
{
    using namespace OIIO::simd;
    const vfloat x  = vfloat::Iota(float(x0));
    const vfloat nx = x + vfloat(float(dx));
    const vfloat last(float(width - 1));
    return (x <= last) & (nx >= vfloat::Zero()) & (nx <= last);
}

/// Whether the window of the block at x0 reaches outside the image's columns.
inline bool block_needs_clipping(int x0, int radius, int width)
{
    return x0 - radius < 0 || x0 + kLanes - 1 + radius >= width;
}

namespace detail {

/// Filters the kLanes pixels starting at (x0, y). `Clip` is false for
/// blocks whose whole window lies inside the image (the common case).
template <bool Clip, class Kernel>
inline void filter_block(const Kernel& kernel, const Planes3& src,
                         const SpatialKernel& spatial, int x0, int y, float* out)
{
    const int r              = spatial.radius();
    const int dy_lo          = std::max(-r, -y);
    const int dy_hi          = std::min(r, src.height - 1 - y);
    const size_t c           = src.index(x0, y);
    const Kernel k           = kernel; // by value: see Planes3View
    const Planes3View planes = src.view();
    const auto centre        = k.centre(c);

    WeightedSum sum;
    for (int dy = dy_lo; dy <= dy_hi; ++dy) {
        const size_t row = src.index(x0, y + dy);
        for (int dx = -r; dx <= r; ++dx) {
            const size_t j   = row + dx;
            const LabVec lab = load_lab(planes, j);
            vfloat w = k.weight(centre, j, lab, vfloat(spatial.log2_weight(dx, dy)));
            if (Clip)
                w = OIIO::simd::select(columns_inside(x0, dx, src.width), w,
                                       vfloat::Zero());
            sum.add(w, lab);
        }
    }
    write_mean(sum, load_lab(planes, c), src.pixel(x0, y),
               std::min(kLanes, src.width - x0), out);
}

} // namespace detail

/// out(x) = sum_y w(x,y) Lab(y) / sum_y w(x,y) over the (2r+1)^2 window of
/// every pixel x of `region` (and the rest of its blocks: a block with no
/// pixel of the region is skipped), clipped to the image. `src` must be padded by
/// padding_for_radius(r); `out` is interleaved Lab. Each pixel's sum depends on its
/// window alone, and the blocks keep the whole image's grid, so a region's pixels come
/// out as the whole image's do, bit for bit.
template <class Kernel>
void filter_window(const Kernel& kernel, const Planes3& src, const SpatialKernel& spatial,
                   float* out, int nthreads, const PixelRegion& region)
{
    const int r             = spatial.radius();
    const int first_block   = region.x_begin / kLanes * kLanes;
    const int region_height = region.y_end - region.y_begin;
    for_each_row(region_height, nthreads, [&](int row) {
        const int y = region.y_begin + row;
        for (int x0 = first_block; x0 < region.x_end; x0 += kLanes) {
            if (!region.any_used(x0, x0 + kLanes, y)) continue;
            if (block_needs_clipping(x0, r, src.width))
                detail::filter_block<true>(kernel, src, spatial, x0, y, out);
            else
                detail::filter_block<false>(kernel, src, spatial, x0, y, out);
        }
    });
}

} // namespace gkf
