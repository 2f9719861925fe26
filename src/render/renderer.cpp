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

/// Sums of one quantity over the samples of a pixel, whole and in the two
/// halves (even- and odd-numbered samples) that give the half buffers.
/// Doubles keep the variance accurate at thousands of samples.
struct ChannelSums {
    double sum[3] = {}, sum2[3] = {}, half_sum[2][3] = {};

    void add(const RGB& v, int sample)
    {
        for (int c = 0; c < 3; ++c) {
            sum[c] += v[c];
            sum2[c] += double(v[c]) * v[c];
            half_sum[sample & 1][c] += v[c];
        }
    }
};

/// Sums over the samples of one pixel.
struct PixelAccumulator {
    struct Bin {
        int count = 0;
        RGB beauty{0}, direct{0}, indirect{0};
    };

    explicit PixelAccumulator(int deep_bins) : bins(size_t(deep_bins)) {}

    void add(const CameraSampleResult& s, int sample, int bin)
    {
        RGB beauty_value = s.direct + s.indirect;
        beauty.add(beauty_value, sample);
        direct.add(s.direct, sample);
        indirect.add(s.indirect, sample);
        collided += s.collided;
        if (s.hit_surface) {
            ++surface_hits;
            gradient_sum += s.surface_gradient;
            depth_sum += s.surface_distance;
        }
        if (bin >= 0) {
            Bin& b = bins[size_t(bin)];
            ++b.count;
            b.beauty += beauty_value;
            b.direct += s.direct;
            b.indirect += s.indirect;
        } else if (!bins.empty()) {
            background.beauty += beauty_value;
            background.direct += s.direct;
            ++background.count;
        }
    }

    /// The motion AOVs of one sample seen at raster (x, y).
    void add_motion(const Scene& scene, const Ray& ray, const CameraSampleResult& s,
                    float x, float y)
    {
        const Vec3 p = ray.at(s.surface_distance);
        if (s.hit_surface) position_sum += p;
        for (size_t n = 0; n < scene.neighbours.size(); ++n) {
            const NeighbourFrame& then = scene.neighbours[n];
            float tx, ty;
            // A point of the medium moves with it; the sky stays at infinity.
            const bool seen =
                s.hit_surface ? then.camera.project(then.medium_motion.point(p), tx, ty)
                              : then.camera.project_direction(ray.direction, tx, ty);
            if (!seen) continue;
            motion_sum[n][0] += tx - x;
            motion_sum[n][1] += ty - y;
            ++motion_count[n];
        }
    }

    ChannelSums beauty, direct, indirect;
    Vec3 position_sum{0};
    double motion_sum[2][2] = {};
    int motion_count[2]     = {};
    int collided = 0, surface_hits = 0;
    Vec3 gradient_sum{0};
    double depth_sum = 0;
    std::vector<Bin> bins;
    Bin background;
};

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
std::vector<DeepSample> make_deep_samples(const PixelAccumulator& acc, int spp,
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

/// The pixel mean, its variance and the two half-buffer means of one layer.
void store_layer(const ChannelSums& sums, int spp, Aov mean, Aov variance, Aov half_a,
                 Aov half_b, size_t pixel, Film& film)
{
    // Even samples: ceil(spp / 2), odd ones: floor(spp / 2).
    const int half_count[2] = {(spp + 1) / 2, spp / 2};
    RGB m, v, h[2];
    for (int c = 0; c < 3; ++c) {
        m[c] = float(sums.sum[c] / spp);
        v[c] = variance_of_mean(sums.sum[c], sums.sum2[c], spp);
        for (int k = 0; k < 2; ++k)
            h[k][c] =
                half_count[k] > 0 ? float(sums.half_sum[k][c] / half_count[k]) : m[c];
    }
    film.set_rgb(mean, pixel, m);
    film.set_rgb(variance, pixel, v);
    film.set_rgb(half_a, pixel, h[0]);
    film.set_rgb(half_b, pixel, h[1]);
}

void store_pixel(const PixelAccumulator& acc, int spp, bool transparent, size_t pixel,
                 Film& film)
{
    store_layer(acc.beauty, spp, Aov::beauty, Aov::variance, Aov::beauty_a, Aov::beauty_b,
                pixel, film);
    store_layer(acc.direct, spp, Aov::direct, Aov::direct_variance, Aov::direct_a,
                Aov::direct_b, pixel, film);
    store_layer(acc.indirect, spp, Aov::indirect, Aov::indirect_variance, Aov::indirect_a,
                Aov::indirect_b, pixel, film);
    const float inv                = 1.0f / float(spp);
    film.at(Aov::beauty, pixel)[3] = transparent ? float(acc.collided) * inv : 1.0f;
    film.at(Aov::mask, pixel)[0]   = float(acc.surface_hits) * inv;
    if (acc.surface_hits > 0) {
        float len = acc.gradient_sum.length();
        film.set_rgb(Aov::gradient, pixel, len > 0 ? acc.gradient_sum / len : Vec3(0));
        film.at(Aov::depth, pixel)[0] = float(acc.depth_sum / acc.surface_hits);
        film.set_rgb(Aov::position, pixel, acc.position_sum / float(acc.surface_hits));
    }
    for (int n = 0; n < 2; ++n)
        if (acc.motion_count[n] > 0)
            for (int c = 0; c < 2; ++c)
                film.at(n == 0 ? Aov::motion_prev : Aov::motion_next, pixel)[c] =
                    float(acc.motion_sum[n][c] / acc.motion_count[n]);
}

/// Adds samples [first, end) of every pixel of `tile` to its accumulator.
/// Each pixel adds its samples in order, and each (pixel, sample) has its own
/// random stream, so the sums do not depend on how the samples are split
/// into passes.
template <typename MediumT>
void trace_tile(const Scene& scene, const MediumT& medium,
                const tbb::blocked_range2d<int>& tile, int first, int end,
                const RenderOptions& options, const DepthRange& range,
                const PixelFilter& filter, const Film& film,
                std::vector<PixelAccumulator>& accumulators)
{
    PathSettings settings;
    settings.max_depth          = scene.render.max_depth;
    settings.background_visible = !scene.render.transparent;
    VolPath<MediumT> integrator(medium, scene.lights, settings);
    auto sampler   = medium.sampler();
    const int bins = options.deep ? options.deep_bins : 0;
    for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
        for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
            const size_t pixel    = film.index(x, y);
            PixelAccumulator& acc = accumulators[pixel];
            for (int s = first; s < end; ++s) {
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
                if (!scene.neighbours.empty()) acc.add_motion(scene, ray, r, sx, sy);
                int bin = -1;
                if (bins > 0 && r.collided) {
                    float u = (r.first_collision - range.near) / (range.far - range.near);
                    bin     = std::clamp(int(u * bins), 0, bins - 1);
                }
                acc.add(r, s, bin);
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

/// Traces the film's samples in passes over the whole image, so that a stop
/// request (RenderOptions::stop) ends the render between two passes with
/// every pixel at the same count; stores that count in the film.
template <typename MediumT>
void trace_passes(const Scene& scene, const MediumT& medium, const RenderOptions& options,
                  Film& film)
{
    const int w = film.width, h = film.height, spp = scene.render.spp;
    const DepthRange range =
        depth_range(medium.bounds(), scene.camera.generate_ray(0, 0).origin);
    const PixelFilter filter(scene.render.pixel_filter);
    std::vector<PixelAccumulator> accumulators(
        film.pixels(), PixelAccumulator(options.deep ? options.deep_bins : 0));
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
                                             options, range, filter, film, accumulators);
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
    film.samples_per_pixel = done;
    arena.execute([&] {
        tbb::parallel_for(size_t(0), film.pixels(), [&](size_t pixel) {
            store_pixel(accumulators[pixel], done, scene.render.transparent, pixel, film);
            if (options.deep)
                film.deep[pixel] = make_deep_samples(accumulators[pixel], done, range,
                                                     !scene.render.transparent);
        });
    });
}

} // namespace

size_t sample_sums_bytes_per_pixel(int deep_bins)
{
    return sizeof(PixelAccumulator) +
           size_t(std::max(0, deep_bins)) * sizeof(PixelAccumulator::Bin);
}

Film render(const Scene& scene, const RenderOptions& options)
{
    Film film(scene.camera.width(), scene.camera.height(), options.deep);
    std::visit([&](const auto& medium) { trace_passes(scene, medium, options, film); },
               scene.medium);
    if (options.guides) {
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
    return film;
}

} // namespace gk
