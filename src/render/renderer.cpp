// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "renderer.h"

#include <chrono>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/progress.h"
#include "guides.h"
#include "volpath.h"

namespace gk {

namespace {

/// Range of distances from the camera at which the medium can be met; the
/// deep bins split it evenly.
struct DepthRange {
    float near = 0, far = 1;
};

DepthRange depth_range(const Box3& box, const Vec3& eye)
{
    DepthRange r;
    Vec3 closest(std::clamp(eye.x, box.min.x, box.max.x),
                 std::clamp(eye.y, box.min.y, box.max.y),
                 std::clamp(eye.z, box.min.z, box.max.z));
    r.near = (closest - eye).length();
    r.far  = r.near;
    for (int c = 0; c < 8; ++c) {
        Vec3 corner((c & 1) ? box.max.x : box.min.x, (c & 2) ? box.max.y : box.min.y,
                    (c & 4) ? box.max.z : box.min.z);
        r.far = std::max(r.far, (corner - eye).length());
    }
    if (r.far <= r.near) r.far = r.near + 1;
    return r;
}

/// Adds one camera sample to the sums of its half.
void add_sample(const CameraSampleResult& s, HalfSums& sums)
{
    const RGB light[HalfSums::kLights] = {s.direct + s.indirect, s.direct, s.indirect};
    for (int l = 0; l < HalfSums::kLights; ++l)
        for (int c = 0; c < 3; ++c) {
            sums.sum[l][c] += light[l][c];
            sums.sum2[l][c] += double(light[l][c]) * light[l][c];
        }
    ++sums.samples;
    sums.collided += s.collided;
    if (s.hit_surface) {
        ++sums.surface_hits;
        for (int c = 0; c < 3; ++c)
            sums.gradient_sum[c] += s.surface_gradient[c];
        sums.depth_sum += s.surface_distance;
    }
}

/// Bins one sample's light by the depth of its first scattering (bin >= 0),
/// or as background.
void add_deep_sample(const CameraSampleResult& s, int bin, PixelSums& pixel)
{
    if (pixel.bins.empty()) return;
    DeepBin& b = bin >= 0 ? pixel.bins[size_t(bin)] : pixel.background;
    ++b.count;
    b.beauty += s.direct + s.indirect;
    b.direct += s.direct;
    if (bin >= 0) b.indirect += s.indirect;
}

/// The motion AOVs of one sample seen at raster (x, y).
void add_motion(const Scene& scene, const Ray& ray, const CameraSampleResult& s, float x,
                float y, HalfSums& sums)
{
    const Vec3 p = ray.at(s.surface_distance);
    if (s.hit_surface)
        for (int c = 0; c < 3; ++c)
            sums.position_sum[c] += p[c];
    for (size_t n = 0; n < scene.neighbours.size(); ++n) {
        const NeighbourFrame& then = scene.neighbours[n];
        float tx, ty;
        // A point of the medium moves with it; the sky stays at infinity.
        const bool seen = s.hit_surface
                              ? then.camera.project(then.medium_motion.point(p), tx, ty)
                              : then.camera.project_direction(ray.direction, tx, ty);
        if (!seen) continue;
        sums.motion_sum[n][0] += tx - x;
        sums.motion_sum[n][1] += ty - y;
        ++sums.motion_count[n];
    }
}

/// Variance of the mean of n samples from their sum and sum of squares.
float variance_of_mean(double sum, double sum2, int n)
{
    if (n < 2) return 0;
    double var = (sum2 - sum * sum / n) / (n - 1);
    return float(std::max(0.0, var) / n);
}

/// Deep samples whose front-to-back "over" composite equals the flat pixel:
/// bin k's opacity is the fraction of the samples reaching it that scatter in
/// it, and its colour is their light divided by the fraction reaching it.
std::vector<DeepSample> make_deep_samples(const PixelSums& acc, int spp,
                                          const DepthRange& range,
                                          bool visible_background)
{
    // Exactly as many as there will be: the film keeps the capacity, and
    // gkrender's memory estimate counts samples, not doublings.
    size_t count = visible_background && acc.background.count > 0;
    for (const auto& b : acc.bins)
        count += b.count > 0;
    std::vector<DeepSample> out;
    out.reserve(count);
    int remaining    = spp;
    float bin_length = (range.far - range.near) / float(acc.bins.size());
    for (size_t k = 0; k < acc.bins.size(); ++k) {
        const auto& b = acc.bins[k];
        if (b.count == 0) continue;
        float inv = 1.0f / float(remaining);
        out.push_back({range.near + k * bin_length, range.near + (k + 1) * bin_length,
                       float(b.count) * inv, b.beauty * inv, b.direct * inv,
                       b.indirect * inv});
        remaining -= b.count;
    }
    if (visible_background && acc.background.count > 0) {
        float inv = 1.0f / float(acc.background.count);
        out.push_back({range.far, range.far, 1.0f, acc.background.beauty * inv,
                       acc.background.direct * inv, RGB(0)});
    }
    return out;
}

/// The pixel mean, its variance and the two half-buffer means of one light.
void store_light(const PixelSums& sums, const HalfSums& total, HalfSums::Light light,
                 Aov mean, Aov variance, Aov half_a, Aov half_b, size_t pixel, Film& film)
{
    const int n = total.samples;
    RGB m, v, h[2];
    for (int c = 0; c < 3; ++c) {
        m[c] = float(total.sum[light][c] / n);
        v[c] = variance_of_mean(total.sum[light][c], total.sum2[light][c], n);
        for (int k = 0; k < 2; ++k) {
            const HalfSums& half = sums.half[k];
            h[k][c] = half.samples > 0 ? float(half.sum[light][c] / half.samples) : m[c];
        }
    }
    film.set_rgb(mean, pixel, m);
    film.set_rgb(variance, pixel, v);
    film.set_rgb(half_a, pixel, h[0]);
    film.set_rgb(half_b, pixel, h[1]);
}

void store_pixel(const PixelSums& sums, bool transparent, size_t pixel, Film& film)
{
    // Always even half + odd half, however the samples were traced.
    const HalfSums total = sums.half[0] + sums.half[1];
    store_light(sums, total, HalfSums::kBeauty, Aov::beauty, Aov::variance, Aov::beauty_a,
                Aov::beauty_b, pixel, film);
    store_light(sums, total, HalfSums::kDirect, Aov::direct, Aov::direct_variance,
                Aov::direct_a, Aov::direct_b, pixel, film);
    store_light(sums, total, HalfSums::kIndirect, Aov::indirect, Aov::indirect_variance,
                Aov::indirect_a, Aov::indirect_b, pixel, film);
    const float inv                = 1.0f / float(total.samples);
    film.at(Aov::beauty, pixel)[3] = transparent ? float(total.collided) * inv : 1.0f;
    film.at(Aov::mask, pixel)[0]   = float(total.surface_hits) * inv;
    if (total.surface_hits > 0) {
        const Vec3 gradient(total.gradient_sum[0], total.gradient_sum[1],
                            total.gradient_sum[2]);
        const Vec3 position(total.position_sum[0], total.position_sum[1],
                            total.position_sum[2]);
        const float len = gradient.length();
        film.set_rgb(Aov::gradient, pixel, len > 0 ? gradient / len : Vec3(0));
        film.at(Aov::depth, pixel)[0] = float(total.depth_sum / total.surface_hits);
        film.set_rgb(Aov::position, pixel, position / float(total.surface_hits));
    }
    for (int n = 0; n < 2; ++n)
        if (total.motion_count[n] > 0)
            for (int c = 0; c < 2; ++c)
                film.at(n == 0 ? Aov::motion_prev : Aov::motion_next, pixel)[c] =
                    float(total.motion_sum[n][c] / total.motion_count[n]);
}

/// Adds samples [first, end) of every pixel of `tile` to its accumulator.
/// Each pixel adds its samples in order, and each (pixel, sample) has its own
/// random stream, so the sums do not depend on how the samples are split
/// into passes.
template <typename MediumT>
void trace_tile(const Scene& scene, const MediumT& medium,
                const tbb::blocked_range2d<int>& tile, int first, int end,
                const RenderOptions& options, const DepthRange& range,
                const PixelFilter& filter, SampleSums& sums)
{
    PathSettings settings;
    settings.max_depth          = scene.render.max_depth;
    settings.background_visible = !scene.render.transparent;
    VolPath<MediumT> integrator(medium, scene.lights, settings);
    auto sampler   = medium.sampler();
    const int bins = options.deep ? options.deep_bins : 0;
    for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
        for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
            const size_t pixel = size_t(y) * sums.width + x;
            PixelSums& acc     = sums.pixels[pixel];
            for (int s = first; s < end; ++s) {
                if (sums.halves != SampleSums::kBoth && (s & 1) != sums.halves) continue;
                Rng rng = Rng::for_sample(scene.render.seed, pixel, uint64_t(s));
                // y's jitter first: the order GCC gave the arguments of the
                // call this replaced, so that earlier renders stay reproducible.
                const float sy = y + filter.offset(rng.uniform());
                const float sx = x + filter.offset(rng.uniform());
                Ray ray        = scene.camera.generate_ray(sx, sy);
                CameraSampleResult r;
                if (options.noise_free_only)
                    integrator.probe_surface(ray, sampler, r);
                else
                    r = integrator.trace(ray, sampler, rng);
                HalfSums& half = acc.half[s & 1];
                if (!scene.neighbours.empty()) add_motion(scene, ray, r, sx, sy, half);
                int bin = -1;
                if (bins > 0 && r.collided) {
                    float u = (r.first_collision - range.near) / (range.far - range.near);
                    bin     = std::clamp(int(u * bins), 0, bins - 1);
                }
                add_sample(r, half);
                add_deep_sample(r, bin, acc);
            }
        }
}

/// Samples per pixel of the next pass: about a second of work at the rate
/// the last pass showed, at most twice its count. The first pass has one
/// sample, so that a render stopped early still has an image, and a stop
/// request waits for at most about a second of work.
int next_pass_samples(int last, double last_seconds, int remaining)
{
    constexpr double kPassSeconds = 1.0;
    if (last == 0) return std::min(1, remaining);
    const double per_sample = last_seconds / last;
    const double wanted     = per_sample > 0 ? kPassSeconds / per_sample : 2.0 * last;
    return std::clamp(int(std::min(wanted, 2.0 * last)), 1, remaining);
}

/// Traces the samples in passes over the whole image, so that a stop
/// request (RenderOptions::stop) ends the render between two passes with
/// every pixel at the same count.
template <typename MediumT>
void trace_passes(const Scene& scene, const MediumT& medium, const RenderOptions& options,
                  SampleSums& sums)
{
    const int w = sums.width, h = sums.height, spp = scene.render.spp;
    const DepthRange range =
        depth_range(medium.bounds(), scene.camera.generate_ray(0, 0).origin);
    const PixelFilter filter(scene.render.pixel_filter);
    ProgressBar progress("gkrender", (long long)w * h * spp, options.progress);
    // Tiles of 16x16 go to TBB's work-stealing scheduler: the cost of a tile
    // varies by orders of magnitude between empty sky and thick cloud, which
    // static row splits balance badly.
    tbb::task_arena arena(options.threads > 0 ? options.threads
                                              : tbb::task_arena::automatic);
    int done = 0, last = 0;
    double last_seconds = 0;
    auto stop_requested = [&] { return options.stop && options.stop->load(); };
    while (done < spp && !(done > 0 && stop_requested())) {
        const int count  = next_pass_samples(last, last_seconds, spp - done);
        const auto start = std::chrono::steady_clock::now();
        arena.execute([&] {
            tbb::parallel_for(tbb::blocked_range2d<int>(0, h, 16, 0, w, 16),
                              [&](const tbb::blocked_range2d<int>& tile) {
                                  trace_tile(scene, medium, tile, done, done + count,
                                             options, range, filter, sums);
                                  progress.advance((long long)tile.rows().size() *
                                                   tile.cols().size() * count);
                              });
        });
        last_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                .count();
        last = count;
        done += count;
    }
    if (done < spp)
        progress.stop();
    else
        progress.finish();
    sums.samples_per_pixel = done;
}

/// The noise-free guide layers, at as many scattering orders as the
/// indirect light can hold.
void add_guides(const Scene& scene, const RenderOptions& options, Film& film)
{
    GuideSettings guides;
    guides.threads = options.threads;
    // The indirect light holds max_depth - 1 orders at most.
    const int orders = std::max(0, scene.render.max_depth - 1);
    if (orders <= guides.scattering_orders) {
        guides.scattering_orders = orders;
        guides.tail              = false;
    }
    render_guides(scene, guides, film);
}

} // namespace

size_t sample_sums_bytes_per_pixel(int deep_bins)
{
    return sizeof(PixelSums) + size_t(std::max(0, deep_bins)) * sizeof(DeepBin);
}

SampleSums trace_samples(const Scene& scene, const RenderOptions& options,
                         SampleSums::Halves halves)
{
    SampleSums sums;
    sums.width  = scene.camera.width();
    sums.height = scene.camera.height();
    sums.halves = halves;
    sums.pixels.assign(size_t(sums.width) * sums.height,
                       PixelSums(options.deep ? options.deep_bins : 0));
    std::visit([&](const auto& medium) { trace_passes(scene, medium, options, sums); },
               scene.medium);
    return sums;
}

Film develop(const Scene& scene, SampleSums&& sums, const RenderOptions& options)
{
    Film film(sums.width, sums.height, options.deep);
    film.samples_per_pixel = sums.samples_per_pixel;
    const DepthRange range = std::visit(
        [&](const auto& medium) {
            return depth_range(medium.bounds(), scene.camera.generate_ray(0, 0).origin);
        },
        scene.medium);
    tbb::task_arena arena(options.threads > 0 ? options.threads
                                              : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(size_t(0), film.pixels(), [&](size_t pixel) {
            store_pixel(sums.pixels[pixel], scene.render.transparent, pixel, film);
            if (options.deep)
                film.deep[pixel] =
                    make_deep_samples(sums.pixels[pixel], sums.samples_per_pixel, range,
                                      !scene.render.transparent);
        });
    });
    sums = SampleSums(); // the guides' fields take their place
    if (options.guides) add_guides(scene, options, film);
    return film;
}

Film render(const Scene& scene, const RenderOptions& options)
{
    return develop(scene, trace_samples(scene, options), options);
}

} // namespace gk
