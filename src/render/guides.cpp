// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "guides.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace gk {

namespace {

/// Cells over exactly the medium's box with cell-centred values, x fastest.
/// They are as near cubic as whole counts allow: a cell that reached past
/// the box would average empty space into the faces' extinction, and the
/// light entering the face next to the camera would seem unattenuated there.
struct CoarseGrid {
    Vec3 origin{0}; // the box's min corner
    Vec3 cell{1};   // edge lengths
    int n[3] = {1, 1, 1};

    size_t count() const { return size_t(n[0]) * n[1] * n[2]; }
    size_t index(int i, int j, int k) const { return (size_t(k) * n[1] + j) * n[0] + i; }
    Vec3 centre(int i, int j, int k) const
    {
        return origin + Vec3(i + 0.5f, j + 0.5f, k + 0.5f) * cell;
    }
};

CoarseGrid make_grid(const Box3& box, int cells_on_longest_axis)
{
    CoarseGrid g;
    const Vec3 size = box.size();
    const float target =
        std::max({size.x, size.y, size.z}) / float(cells_on_longest_axis);
    for (int a = 0; a < 3; ++a) {
        g.n[a]    = std::max(1, int(std::ceil(size[a] / target)));
        g.cell[a] = size[a] / float(g.n[a]);
    }
    g.origin = box.min;
    return g;
}

/// Trilinear interpolation of the `stride` interleaved values per cell at world
/// point p, clamped to the edge cells, into out[0, stride).
void trilinear(const CoarseGrid& g, const std::vector<float>& values, int stride,
               const Vec3& p, float* out)
{
    int i0[3];
    float f[3];
    for (int a = 0; a < 3; ++a) {
        const float u =
            std::clamp((p[a] - g.origin[a]) / g.cell[a] - 0.5f, 0.0f, float(g.n[a] - 1));
        i0[a] = std::min(int(u), std::max(0, g.n[a] - 2));
        f[a]  = g.n[a] > 1 ? u - float(i0[a]) : 0.0f;
    }
    for (int s = 0; s < stride; ++s)
        out[s] = 0;
    for (int corner = 0; corner < 8; ++corner) {
        int idx[3];
        float w = 1;
        for (int a = 0; a < 3; ++a) {
            const int bit = (corner >> a) & 1;
            idx[a]        = std::min(i0[a] + bit, g.n[a] - 1);
            w *= bit ? f[a] : 1 - f[a];
        }
        if (w == 0) continue;
        const float* v = &values[g.index(idx[0], idx[1], idx[2]) * size_t(stride)];
        for (int s = 0; s < stride; ++s)
            out[s] += w * v[s];
    }
}

/// Where a cell's upstream point lies for a sweep along w: one slice back
/// along the dominant axis, bilinearly between four cells of that slice.
/// Cells outside the grid take the caller's boundary value.
struct Upstream {
    long corner[4]; // cell indices, -1 outside the grid
    float weight[4];
    float distance; // from the upstream point to the cell centre

    float sample(const std::vector<float>& field, float boundary) const
    {
        float v = 0;
        for (int k = 0; k < 4; ++k)
            v += weight[k] * (corner[k] >= 0 ? field[size_t(corner[k])] : boundary);
        return v;
    }
    /// The same for a field of RGB per cell, zero outside the grid.
    RGB sample_rgb(const std::vector<RGB>& field) const
    {
        RGB v(0);
        for (int k = 0; k < 4; ++k)
            if (corner[k] >= 0) v += field[size_t(corner[k])] * weight[k];
        return v;
    }
};

/// The axis along which w crosses cells fastest, and the distance from a
/// cell centre to its upstream point one cell back along that axis.
int sweep_axis(const CoarseGrid& g, const Vec3& w)
{
    int a = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(w[k]) / g.cell[k] > std::abs(w[a]) / g.cell[a]) a = k;
    return a;
}
float upstream_distance(const CoarseGrid& g, const Vec3& w)
{
    const int a = sweep_axis(g, w);
    return g.cell[a] / std::abs(w[a]);
}

/// Visits every cell so that its upstream slice (against the travel direction
/// w) is done before it: visit(cell, upstream). Cells of a slice run in
/// parallel. This is the semi-Lagrangian plane sweep of discrete ordinates.
template <class Visit>
void sweep(const CoarseGrid& g, const Vec3& w, const Visit& visit)
{
    // One cell back along the sweep axis, the upstream point is less than
    // one cell away along the other two.
    const int a = sweep_axis(g, w);
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const int step       = w[a] > 0 ? 1 : -1;
    const float distance = upstream_distance(g, w);
    // Offset of the upstream point, in cells, along b and c: within [-1, 1].
    const float ob = -w[b] * distance / g.cell[b], oc = -w[c] * distance / g.cell[c];
    const int fb = int(std::floor(ob)), fc = int(std::floor(oc));
    const float tb = ob - float(fb), tc = oc - float(fc);
    for (int s = 0; s < g.n[a]; ++s) {
        const int ia = step > 0 ? s : g.n[a] - 1 - s;
        tbb::parallel_for(tbb::blocked_range<int>(0, g.n[c]), [&](const auto& rows) {
            for (int ic = rows.begin(); ic < rows.end(); ++ic)
                for (int ib = 0; ib < g.n[b]; ++ib) {
                    int coord[3];
                    coord[a] = ia, coord[b] = ib, coord[c] = ic;
                    const size_t cell = g.index(coord[0], coord[1], coord[2]);
                    Upstream up;
                    up.distance = distance;
                    for (int k = 0; k < 4; ++k) {
                        const int jb = ib + fb + (k & 1), jc = ic + fc + (k >> 1);
                        const int ja = ia - step;
                        up.weight[k] = ((k & 1) ? tb : 1 - tb) * ((k >> 1) ? tc : 1 - tc);
                        const bool inside = ja >= 0 && ja < g.n[a] && jb >= 0 &&
                                            jb < g.n[b] && jc >= 0 && jc < g.n[c];
                        int u[3];
                        u[a] = ja, u[b] = jb, u[c] = jc;
                        up.corner[k] = inside ? long(g.index(u[0], u[1], u[2])) : -1;
                    }
                    visit(cell, up);
                }
        });
    }
}

/// Extinction averaged over 2^3 points per cell.
template <class MediumT>
std::vector<float> extinction_grid(const MediumT& medium, const CoarseGrid& g)
{
    std::vector<float> sigma(g.count());
    tbb::parallel_for(tbb::blocked_range<int>(0, g.n[2]), [&](const auto& slabs) {
        auto sampler = medium.sampler();
        for (int k = slabs.begin(); k < slabs.end(); ++k)
            for (int j = 0; j < g.n[1]; ++j)
                for (int i = 0; i < g.n[0]; ++i) {
                    const Vec3 c = g.centre(i, j, k);
                    float sum    = 0;
                    for (int s = 0; s < 8; ++s) {
                        const Vec3 offset((s & 1) ? 0.25f : -0.25f,
                                          (s & 2) ? 0.25f : -0.25f,
                                          (s & 4) ? 0.25f : -0.25f);
                        sum += sampler.sigma_t(c + offset * g.cell);
                    }
                    sigma[g.index(i, j, k)] = sum / 8;
                }
    });
    return sigma;
}

/// Transmittance from every cell centre to a light travelling along w,
/// by trapezoidal optical depth between a cell and its upstream point.
std::vector<float> light_transmittance(const CoarseGrid& g,
                                       const std::vector<float>& sigma, const Vec3& w)
{
    std::vector<float> t(g.count(), 1.0f);
    sweep(g, w, [&](size_t cell, const Upstream& up) {
        const float tau = 0.5f * (sigma[cell] + up.sample(sigma, 0.0f)) * up.distance;
        t[cell]         = up.sample(t, 1.0f) * std::exp(-tau);
    });
    return t;
}

/// The discrete ordinates: the 6 axes and the 8 cube diagonals, each standing
/// for an equal share of the sphere. Measured on Cloud and Smoke (160^2
/// against 4096 spp): the diagonals cut the ray effects of the axes alone,
/// and the denoiser's indirect error fell 6-9 %.
const std::vector<Vec3>& ordinates()
{
    static const std::vector<Vec3> w = [] {
        std::vector<Vec3> v;
        for (int d = 0; d < 6; ++d) {
            Vec3 axis(0);
            axis[d / 2] = (d & 1) ? -1.0f : 1.0f;
            v.push_back(axis);
        }
        for (int c = 0; c < 8; ++c)
            v.push_back(
                Vec3((c & 1) ? -1.f : 1.f, (c & 2) ? -1.f : 1.f, (c & 4) ? -1.f : 1.f) /
                std::sqrt(3.0f));
        return v;
    }();
    return w;
}

/// Over one cell step of length `distance` at constant extinction: the
/// radiance's transmittance, and the gain of the light emitted along it.
struct CellStep {
    std::vector<float> transmittance, gain;

    CellStep(const std::vector<float>& sigma, float distance)
        : transmittance(sigma.size()), gain(sigma.size())
    {
        for (size_t i = 0; i < sigma.size(); ++i) {
            const float tau  = sigma[i] * distance;
            transmittance[i] = std::exp(-tau);
            gain[i]          = tau > 1e-4f ? (1 - transmittance[i]) / sigma[i] : distance;
        }
    }
};

/// The fluence of the light emitted by `emission` (isotropic radiance per unit
/// length, RGB), transported by discrete-ordinates sweeps along ordinates().
/// Radiance along each ordinate is integrated exactly over a cell of constant
/// extinction; steps[k] is ordinates()[k]'s step from its upstream point.
std::vector<RGB> sweep_fluence(const CoarseGrid& g, const std::vector<CellStep>& steps,
                               const std::vector<RGB>& emission)
{
    std::vector<RGB> fluence(g.count(), RGB(0)), radiance(g.count());
    const float solid_angle = 4 * kPi / float(ordinates().size());
    for (size_t k = 0; k < ordinates().size(); ++k) {
        const CellStep& step = steps[k];
        sweep(g, ordinates()[k], [&](size_t cell, const Upstream& up) {
            radiance[cell] = up.sample_rgb(radiance) * step.transmittance[cell] +
                             emission[cell] * step.gain[cell];
        });
        for (size_t i = 0; i < g.count(); ++i)
            fluence[i] += radiance[i] * solid_angle;
    }
    return fluence;
}

/// Fluence of light that has scattered at least once, per channel:
/// `orders` sweeps of isotropic scattering, then the geometric series of the
/// last two orders' ratio as the tail (the diffusion regime, where each order
/// is a near-constant fraction of the one before).
std::vector<RGB> multiple_scattering_fluence(const CoarseGrid& g,
                                             const std::vector<float>& sigma,
                                             const std::vector<RGB>& uncollided,
                                             const RGB& albedo, int orders, bool tail)
{
    const size_t n = g.count();
    std::vector<CellStep> steps;
    for (const Vec3& w : ordinates())
        steps.emplace_back(sigma, upstream_distance(g, w));
    std::vector<RGB> total(n, RGB(0)), emission(n), fluence(n, RGB(0));
    for (size_t i = 0; i < n; ++i)
        emission[i] = albedo * uncollided[i] * (sigma[i] / (4 * kPi));
    RGB last_sum(0), before_sum(0);
    for (int k = 1; k <= orders; ++k) {
        fluence = sweep_fluence(g, steps, emission);
        RGB sum(0);
        for (size_t i = 0; i < n; ++i) {
            total[i] += fluence[i];
            sum += fluence[i];
            emission[i] = albedo * fluence[i] * (sigma[i] / (4 * kPi));
        }
        before_sum = last_sum;
        last_sum   = sum;
    }
    if (!tail) return total;
    RGB tail_factor;
    for (int c = 0; c < 3; ++c) {
        const double ratio =
            before_sum[c] > 0 ? std::clamp(double(last_sum[c]) / before_sum[c], 0.0, 0.95)
                              : 0.0;
        tail_factor[c] = float(ratio / (1 - ratio));
    }
    for (size_t i = 0; i < n; ++i)
        total[i] += fluence[i] * tail_factor;
    return total;
}

/// Per cell: the transmittance to each light, then the multiple-scattering
/// fluence RGB, interleaved so that one trilinear stencil reads them all.
struct GuideField {
    CoarseGrid grid;
    std::vector<LightDirection> lights;
    std::vector<float> values;
    int stride() const { return int(lights.size()) + 3; }
};

template <class MediumT>
GuideField guide_field(const MediumT& medium, const Lights& lights,
                       const GuideSettings& settings)
{
    GuideField f;
    f.grid                         = make_grid(medium.bounds(), settings.grid_cells);
    f.lights                       = guide_light_directions(lights);
    const size_t n                 = f.grid.count();
    const std::vector<float> sigma = extinction_grid(medium, f.grid);
    std::vector<RGB> uncollided(n, RGB(0));
    std::vector<std::vector<float>> transmittance;
    for (const LightDirection& l : f.lights) {
        transmittance.push_back(light_transmittance(f.grid, sigma, l.direction));
        for (size_t i = 0; i < n; ++i)
            uncollided[i] += l.irradiance * transmittance.back()[i];
    }
    const std::vector<RGB> scattered =
        multiple_scattering_fluence(f.grid, sigma, uncollided, medium.albedo(),
                                    settings.scattering_orders, settings.tail);
    const int stride = f.stride();
    f.values.resize(n * size_t(stride));
    for (size_t i = 0; i < n; ++i) {
        float* v = &f.values[i * size_t(stride)];
        for (size_t l = 0; l < f.lights.size(); ++l)
            v[l] = transmittance[l][i];
        for (int c = 0; c < 3; ++c)
            v[f.lights.size() + c] = scattered[i][c];
    }
    return f;
}

struct PixelGuides {
    RGB direct{0}, indirect{0};
    RGB transmitted{0}; // the background seen through the medium, in `direct` too
    float optical_depth = 0;
};

/// Quadrature along one camera ray: each step of constant extinction scatters
/// T (1 - exp(-sigma dt)) albedo of the light arriving there.
template <class MediumT>
PixelGuides trace_guides(const MediumT& medium, typename MediumT::Sampler& sampler,
                         const GuideField& field, const Lights& lights,
                         bool background_visible, const Ray& ray)
{
    PixelGuides out;
    const size_t num_lights = field.lights.size();
    std::vector<RGB> phase_irradiance(num_lights);
    for (size_t l = 0; l < num_lights; ++l)
        phase_irradiance[l] =
            field.lights[l].irradiance *
            medium.phase().eval(-ray.direction, -field.lights[l].direction);
    const RGB albedo = medium.albedo();
    const float step =
        0.25f * std::min({field.grid.cell.x, field.grid.cell.y, field.grid.cell.z});
    std::vector<float> values(size_t(field.stride()));
    float transmittance = 1;
    float t0, t1;
    if (intersect_box(medium.bounds(), ray, kInfty, t0, t1)) {
        auto walk = sampler.along(ray);
        walk.for_each_majorant(t0, t1, [&](const MajorantSegment& seg) {
            if (!(seg.sigma_maj > 0)) return true;
            // An integer count of steps: t += step stops advancing where t is
            // 2^23 steps from the camera.
            const int steps = std::max(1, int(std::ceil((seg.t1 - seg.t0) / step)));
            const float dt  = (seg.t1 - seg.t0) / float(steps);
            for (int k = 0; k < steps; ++k) {
                const float t     = seg.t0 + float(k) * dt;
                const float sigma = walk.sigma_t(t + 0.5f * dt);
                const float tau   = sigma * dt;
                if (tau <= 0) continue;
                trilinear(field.grid, field.values, field.stride(), ray.at(t + 0.5f * dt),
                          values.data());
                const float scattered = transmittance * (1 - std::exp(-tau));
                RGB in_direct(0);
                for (size_t l = 0; l < num_lights; ++l)
                    in_direct += phase_irradiance[l] * values[l];
                const RGB in_indirect(values[num_lights], values[num_lights + 1],
                                      values[num_lights + 2]);
                out.direct += albedo * in_direct * scattered;
                out.indirect += albedo * in_indirect * (scattered / (4 * kPi));
                out.optical_depth += tau;
                transmittance *= std::exp(-tau);
                // Nothing behind this point can change the guides visibly.
                if (transmittance < 1e-4f) return false;
            }
            return true;
        });
    }
    if (background_visible) {
        for (const auto& light : lights)
            out.transmitted += light->escaped_radiance(ray.direction) * transmittance;
        out.direct += out.transmitted;
    }
    return out;
}

} // namespace

std::vector<LightDirection> guide_light_directions(const Lights& lights)
{
    std::vector<LightDirection> out;
    for (const auto& light : lights)
        for (const LightDirection& d : light->as_directions()) {
            auto same =
                std::find_if(out.begin(), out.end(), [&](const LightDirection& o) {
                    return o.direction.x == d.direction.x &&
                           o.direction.y == d.direction.y &&
                           o.direction.z == d.direction.z;
                });
            if (same == out.end())
                out.push_back(d);
            else
                same->irradiance += d.irradiance;
        }
    return out;
}

double guide_field_bytes(size_t directions, const GuideSettings& settings)
{
    const double cells = std::pow(double(settings.grid_cells), 3);
    // Per cell, besides a transmittance in the sweep and one in the field
    // per direction: the extinction, the sweeps' transmittance and gain per
    // ordinate, and a dozen RGB sums of the scattering orders.
    const double floats = 2.0 * double(directions) + 2.0 * ordinates().size() + 40;
    return cells * floats * sizeof(float);
}

void render_guides(const Scene& scene, const GuideSettings& settings, Film& film)
{
    tbb::task_arena arena(settings.threads > 0 ? settings.threads
                                               : tbb::task_arena::automatic);
    arena.execute([&] {
        std::visit(
            [&](const auto& medium) {
                const GuideField field = guide_field(medium, scene.lights, settings);
                const bool background  = !scene.render.transparent;
                tbb::parallel_for(
                    tbb::blocked_range<int>(0, film.height), [&](const auto& rows) {
                        auto sampler = medium.sampler();
                        for (int y = rows.begin(); y < rows.end(); ++y)
                            for (int x = 0; x < film.width; ++x) {
                                const Ray ray =
                                    scene.camera.generate_ray(x + 0.5f, y + 0.5f);
                                const PixelGuides g =
                                    trace_guides(medium, sampler, field, scene.lights,
                                                 background, ray);
                                const size_t p = film.index(x, y);
                                film.set_rgb(Aov::guide_direct, p, g.direct);
                                film.set_rgb(Aov::guide_indirect, p, g.indirect);
                                film.set_rgb(Aov::guide_transmitted, p, g.transmitted);
                                film.at(Aov::optical_depth, p)[0] = g.optical_depth;
                            }
                    });
            },
            scene.medium);
    });
}

} // namespace gk
