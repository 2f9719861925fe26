#include "renderer.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/progress.h"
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

/// Sums over the samples of one pixel. Doubles keep the variance accurate at
/// thousands of samples.
struct PixelAccumulator {
    struct Bin {
        int count = 0;
        RGB beauty{0}, direct{0}, indirect{0};
    };

    explicit PixelAccumulator(int deep_bins) : bins(size_t(deep_bins)) {}

    void add(const CameraSampleResult& s, int bin)
    {
        RGB beauty = s.direct + s.indirect;
        for (int c = 0; c < 3; ++c) {
            sum_beauty[c] += beauty[c];
            sum2_beauty[c] += double(beauty[c]) * beauty[c];
            sum_direct[c] += s.direct[c];
            sum_indirect[c] += s.indirect[c];
            sum2_indirect[c] += double(s.indirect[c]) * s.indirect[c];
        }
        collided += s.collided;
        if (s.hit_surface) {
            ++surface_hits;
            gradient_sum += s.surface_gradient;
            depth_sum += s.surface_distance;
        }
        if (bin >= 0) {
            Bin& b = bins[size_t(bin)];
            ++b.count;
            b.beauty += beauty;
            b.direct += s.direct;
            b.indirect += s.indirect;
        } else if (!bins.empty()) {
            background.beauty += beauty;
            background.direct += s.direct;
            ++background.count;
        }
    }

    double sum_beauty[3] = {}, sum2_beauty[3] = {}, sum_direct[3] = {},
           sum_indirect[3] = {}, sum2_indirect[3] = {};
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
    std::vector<DeepSample> out;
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

template <typename MediumT>
void render_tile(const Scene& scene, const MediumT& medium,
                 const tbb::blocked_range2d<int>& tile, const RenderOptions& options,
                 const DepthRange& range, Film& film)
{
    PathSettings settings;
    settings.max_depth          = scene.render.max_depth;
    settings.background_visible = !scene.render.transparent;
    VolPath<MediumT> integrator(medium, scene.lights, settings);
    auto sampler   = medium.sampler();
    const int spp  = scene.render.spp;
    const int bins = options.deep ? options.deep_bins : 0;
    for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
        for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
            size_t pixel = film.index(x, y);
            PixelAccumulator acc(bins);
            for (int s = 0; s < spp; ++s) {
                Rng rng = Rng::for_sample(scene.render.seed, pixel, uint64_t(s));
                Ray ray = scene.camera.generate_ray(x + rng.uniform(), y + rng.uniform());
                CameraSampleResult r = integrator.trace(ray, sampler, rng);
                int bin              = -1;
                if (bins > 0 && r.collided) {
                    float u = (r.first_collision - range.near) / (range.far - range.near);
                    bin     = std::clamp(int(u * bins), 0, bins - 1);
                }
                acc.add(r, bin);
            }
            float inv = 1.0f / float(spp);
            for (int c = 0; c < 3; ++c) {
                film.rgba[4 * pixel + c] = float(acc.sum_beauty[c] * inv);
                film.direct[pixel][c]    = float(acc.sum_direct[c] * inv);
                film.indirect[pixel][c]  = float(acc.sum_indirect[c] * inv);
                film.variance[pixel][c] =
                    variance_of_mean(acc.sum_beauty[c], acc.sum2_beauty[c], spp);
                film.indirect_variance[pixel][c] =
                    variance_of_mean(acc.sum_indirect[c], acc.sum2_indirect[c], spp);
            }
            film.rgba[4 * pixel + 3] =
                scene.render.transparent ? float(acc.collided) * inv : 1.0f;
            film.mask[pixel] = float(acc.surface_hits) * inv;
            if (acc.surface_hits > 0) {
                float len            = acc.gradient_sum.length();
                film.gradient[pixel] = len > 0 ? acc.gradient_sum / len : Vec3(0);
                film.depth[pixel]    = float(acc.depth_sum / acc.surface_hits);
            }
            if (bins > 0)
                film.deep[pixel] =
                    make_deep_samples(acc, spp, range, !scene.render.transparent);
        }
}

} // namespace

Film render(const Scene& scene, const RenderOptions& options)
{
    const int w = scene.camera.width(), h = scene.camera.height();
    Film film(w, h, options.deep);
    std::visit(
        [&](const auto& medium) {
            DepthRange range =
                depth_range(medium.bounds(), scene.camera.generate_ray(0, 0).origin);
            ProgressBar progress("gkrender", (long long)w * h, options.progress);
            // Tiles of 16x16 go to TBB's work-stealing scheduler: the cost of a
            // tile varies by orders of magnitude between empty sky and thick
            // cloud, which static row splits balance badly.
            tbb::task_arena arena(options.threads > 0 ? options.threads
                                                      : tbb::task_arena::automatic);
            arena.execute([&] {
                tbb::parallel_for(
                    tbb::blocked_range2d<int>(0, h, 16, 0, w, 16),
                    [&](const tbb::blocked_range2d<int>& tile) {
                        render_tile(scene, medium, tile, options, range, film);
                        progress.advance(tile.rows().size() * tile.cols().size());
                    });
            });
            progress.finish();
        },
        scene.medium);
    return film;
}

} // namespace gk
