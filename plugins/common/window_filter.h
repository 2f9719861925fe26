// Shared machinery of the window filters: planar (SoA) images, the spatial
// weight table, and one SIMD driver that walks a clipped (2r+1)^2 window.
//
// Each filter supplies only its weight, as a small "kernel" struct:
//
//     struct Kernel {
//         struct Centre { ... };                  // what the weight needs of x
//         Centre centre(size_t x) const;         // 8 centres at plane index x
//         vfloat weight(const Centre& c, size_t y, const LabVec& lab_y,
//                       const SpatialTerm& s) const;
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
#include <cmath>
#include <cstddef>
#include <vector>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/simd.h>

namespace gkf {

using vfloat         = OIIO::simd::vfloat8;
using vbool          = OIIO::simd::vbool8;
constexpr int kLanes = vfloat::elements;

/// One float channel of a width x height image, row-major, with `pad` spare
/// zero elements before the first and after the last pixel.
class Plane {
public:
    Plane() = default;
    Plane(int width, int height, int pad)
        : storage_(size_t(width) * height + 2 * size_t(pad), 0.0f), pad_(pad)
    {
    }
    float* data() { return storage_.data() + pad_; }
    const float* data() const { return storage_.data() + pad_; }
    float& operator[](size_t i) { return data()[i]; }
    float operator[](size_t i) const { return data()[i]; }

private:
    std::vector<float> storage_;
    int pad_ = 0;
};

/// Three planes (L*, a*, b* or a 3-vector field) of one image.
struct Planes3 {
    int width = 0, height = 0;
    Plane c[3];

    Planes3() = default;
    Planes3(int w, int h, int pad)
        : width(w), height(h), c{Plane(w, h, pad), Plane(w, h, pad), Plane(w, h, pad)}
    {
    }
    size_t index(int x, int y) const { return size_t(y) * width + x; }
    size_t size() const { return size_t(width) * height; }
};

/// Padding that lets a block of kLanes pixels read its whole window.
inline int padding_for_radius(int radius)
{
    return radius + kLanes;
}

inline Planes3 deinterleave(const float* pixels, int width, int height, int pad)
{
    Planes3 planes(width, height, pad);
    for (size_t i = 0, n = planes.size(); i < n; ++i)
        for (int k = 0; k < 3; ++k)
            planes.c[k][i] = pixels[3 * i + k];
    return planes;
}

/// The Lab values of kLanes neighbouring pixels.
struct LabVec {
    vfloat L, a, b;
};

inline LabVec load_lab(const Planes3& p, size_t i)
{
    return {vfloat(p.c[0].data() + i), vfloat(p.c[1].data() + i),
            vfloat(p.c[2].data() + i)};
}

/// Squared Euclidean distance, Delta E*ab squared.
inline vfloat distance2(const LabVec& p, const LabVec& q)
{
    const vfloat dL = p.L - q.L, da = p.a - q.a, db = p.b - q.b;
    return OIIO::simd::madd(dL, dL, OIIO::simd::madd(da, da, db * db));
}

/// The domain kernel wD = exp(-|X-Y|^2 / 2 sigma^2) of one window offset,
/// also as its exponent, so that a filter can fold it into its own exp.
struct SpatialTerm {
    float weight;
    float exponent;
};

/// wD for every offset of a (2r+1)^2 window, computed once per run.
class SpatialKernel {
public:
    SpatialKernel(int radius, double sigma) : radius_(radius), side_(2 * radius + 1)
    {
        terms_.reserve(size_t(side_) * side_);
        for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx) {
                double e = -double(dx * dx + dy * dy) / (2.0 * sigma * sigma);
                terms_.push_back({float(std::exp(e)), float(e)});
            }
    }
    int radius() const { return radius_; }
    const SpatialTerm& at(int dx, int dy) const
    {
        return terms_[size_t(dy + radius_) * side_ + (dx + radius_)];
    }

private:
    int radius_, side_;
    std::vector<SpatialTerm> terms_;
};

/// Runs `row_fn(y)` for every row, on `nthreads` threads (0 = all).
template <class RowFn>
void for_each_row(int height, int nthreads, const RowFn& row_fn)
{
    OIIO::parallel_for_chunked(
        0, height, 0,
        [&](int64_t y0, int64_t y1) {
            for (int64_t y = y0; y < y1; ++y)
                row_fn(int(y));
        },
        OIIO::paropt(nthreads));
}

namespace detail {

/// Filters the kLanes pixels starting at (x0, y). `Clip` is false for
/// blocks whose whole window lies inside the image (the common case).
template <bool Clip, class Kernel>
inline void filter_block(const Kernel& kernel, const Planes3& src,
                         const SpatialKernel& spatial, int x0, int y, float* out)
{
    using namespace OIIO::simd;
    const int r       = spatial.radius();
    const int dy_lo   = std::max(-r, -y);
    const int dy_hi   = std::min(r, src.height - 1 - y);
    const size_t c    = src.index(x0, y);
    const auto centre = kernel.centre(c);
    const vfloat xs   = vfloat::Iota(float(x0));
    const vfloat last_column(float(src.width - 1));

    vfloat sum_w(0.0f), sum_L(0.0f), sum_a(0.0f), sum_b(0.0f);
    for (int dy = dy_lo; dy <= dy_hi; ++dy) {
        const size_t row = src.index(x0, y + dy);
        for (int dx = -r; dx <= r; ++dx) {
            const size_t j   = row + dx;
            const LabVec lab = load_lab(src, j);
            vfloat w         = kernel.weight(centre, j, lab, spatial.at(dx, dy));
            if (Clip) {
                const vfloat nx = xs + vfloat(float(dx));
                w               = select((nx >= vfloat::Zero()) & (nx <= last_column), w,
                                         vfloat::Zero());
            }
            sum_w += w;
            sum_L = madd(w, lab.L, sum_L);
            sum_a = madd(w, lab.a, sum_a);
            sum_b = madd(w, lab.b, sum_b);
        }
    }
    // Every weight can underflow only when the centre itself has weight
    // ~0 (possible for the extended and trilateral filters); keep x then.
    const LabVec self  = load_lab(src, c);
    const vbool usable = sum_w > vfloat::Zero();
    const vfloat inv   = select(usable, vfloat(1.0f) / sum_w, vfloat::Zero());
    float L[kLanes], a[kLanes], b[kLanes];
    select(usable, sum_L * inv, self.L).store(L);
    select(usable, sum_a * inv, self.a).store(a);
    select(usable, sum_b * inv, self.b).store(b);
    const int lanes = std::min(kLanes, src.width - x0);
    for (int i = 0; i < lanes; ++i) {
        out[3 * (c + i) + 0] = L[i];
        out[3 * (c + i) + 1] = a[i];
        out[3 * (c + i) + 2] = b[i];
    }
}

} // namespace detail

/// out(x) = sum_y w(x,y) Lab(y) / sum_y w(x,y) over the (2r+1)^2 window of
/// every pixel x, clipped to the image. `src` must be padded by
/// padding_for_radius(r); `out` is interleaved Lab.
template <class Kernel>
void filter_window(const Kernel& kernel, const Planes3& src, const SpatialKernel& spatial,
                   float* out, int nthreads)
{
    const int r = spatial.radius();
    for_each_row(src.height, nthreads, [&](int y) {
        for (int x0 = 0; x0 < src.width; x0 += kLanes) {
            if (x0 - r >= 0 && x0 + kLanes - 1 + r < src.width)
                detail::filter_block<false>(kernel, src, spatial, x0, y, out);
            else
                detail::filter_block<true>(kernel, src, spatial, x0, y, out);
        }
    });
}

/// exp(-d2 / (2 sigma^2)) folds to fast_exp(d2 * minus_half_inv_sq(sigma)).
inline float minus_half_inv_sq(double sigma)
{
    return float(-0.5 / (sigma * sigma));
}

} // namespace gkf
