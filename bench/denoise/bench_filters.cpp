// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Times the four filter plugins (through the plugin host, as gkdenoise runs
// them) and cv::bilateralFilter on the same synthetic Lab image, and reports
// medians: the 400x400 13x13 comparison of issue 3, then the gradient
// filter's growth with image size and window size.
//
//   bench_filters [--threads N] [--reps N] [--quick] [--only NAME]
//                 [--plugin-dir DIR]
//
// --only NAME times just that plugin at 400x400, 13x13, without OpenCV: the
// short run to put under `valgrind --tool=callgrind` or `perf record`.
// --plugin-dir DIR loads the plugins from DIR instead of the build's folder,
// so that a saved copy of an earlier build can be timed in the same run.
//
// GKDENOISE_ISA=x86-64 (or x86-64-v3) caps the plugin build the host loads.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "denoise/plugin_host.h"

namespace {

struct Options {
    int threads = 2;
    int reps    = 51; // for 400x400; bigger images scale this down
    bool quick  = false;
    std::string only; // a single filter, for profiling
    std::string plugin_dir = GK_BENCH_PLUGIN_DIR;
    std::vector<std::pair<int, int>> sizes; // --size WxH: only these, gradient vs OpenCV
};

/// A noisy Lab image with a smoothly turning unit gradient field, like the
/// indirect layer of a render of a medium.
struct BenchImage {
    int width, height;
    std::vector<float> lab, gradient;
};

BenchImage make_image(int width, int height)
{
    BenchImage img{width, height, std::vector<float>(size_t(width) * height * 3),
                   std::vector<float>(size_t(width) * height * 3)};
    std::mt19937 rng(42);
    std::normal_distribution<float> noise(0.0f, 6.0f);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const size_t i = 3 * (size_t(y) * width + x);
            const float u = float(x) / width, v = float(y) / height;
            img.lab[i + 0] =
                55.0f + 25.0f * std::sin(9.0f * u) * std::cos(7.0f * v) + noise(rng);
            img.lab[i + 1]    = 8.0f * std::cos(5.0f * u + 3.0f * v) + noise(rng);
            img.lab[i + 2]    = -10.0f + 20.0f * v + noise(rng);
            const float angle = 6.0f * u + 4.0f * v;
            const float g[3]  = {std::cos(angle), std::sin(angle), 0.5f};
            const float len   = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            for (int c = 0; c < 3; ++c)
                img.gradient[i + c] = g[c] / len;
        }
    return img;
}

/// Median wall time of `reps` calls, in milliseconds, after one warm-up.
double median_ms(int reps, const std::function<void()>& work)
{
    work();
    std::vector<double> ms;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        work();
        const auto t1 = std::chrono::steady_clock::now();
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
    return ms[ms.size() / 2];
}

class Bench {
public:
    explicit Bench(const Options& opt) : opt_(opt), registry_({opt.plugin_dir})
    {
        cv::setNumThreads(opt.threads);
    }

    const gk::FilterPlugin& plugin(const std::string& name)
    {
        std::string error;
        const gk::FilterPlugin* p = registry_.find(name, error);
        if (!p) {
            std::fprintf(stderr, "bench_filters: %s\n", error.c_str());
            std::exit(1);
        }
        return *p;
    }

    double time_filter(const std::string& name, const BenchImage& img, int radius,
                       int reps)
    {
        const gk::FilterPlugin& p = plugin(name);
        std::vector<double> params;
        std::string error;
        if (!p.resolve_params({{"radius", std::to_string(radius)}}, params, error))
            fail(error);
        std::vector<float> out(img.lab.size());
        return median_ms(reps, [&] {
            if (!p.run(img.width, img.height, img.lab.data(), img.gradient.data(),
                       out.data(), params, opt_.threads, error))
                fail(error);
        });
    }

    /// cv::bilateralFilter with the gradient filter's sigmas: sigmaColor is
    /// in the same Lab units, sigmaSpace in pixels, d = the window side.
    double time_opencv(const BenchImage& img, int radius, int reps)
    {
        const cv::Mat src(img.height, img.width, CV_32FC3,
                          const_cast<float*>(img.lab.data()));
        cv::Mat dst;
        return median_ms(
            reps, [&] { cv::bilateralFilter(src, dst, 2 * radius + 1, 10.0, 2.0); });
    }

    int reps_for(double pixels) const
    {
        const double scale = pixels / (400.0 * 400.0);
        return std::max(opt_.quick ? 1 : 3, int(opt_.reps / scale));
    }

    void print_header()
    {
        std::printf("plugins: %s (%d threads)\n\n", plugin("gradient").path().c_str(),
                    opt_.threads);
    }

    void comparison()
    {
        const BenchImage img = make_image(400, 400);
        std::printf("## 400x400, 13x13 window, median of %d\n\n", opt_.reps);
        std::printf("| filter | median ms |\n|---|---:|\n");
        double gradient_ms = 0;
        for (const char* name : {"bilateral", "extbilateral", "trilateral", "gradient"}) {
            const double ms = time_filter(name, img, 6, opt_.reps);
            if (std::strcmp(name, "gradient") == 0) gradient_ms = ms;
            std::printf("| %s | %.2f |\n", name, ms);
        }
        const double opencv_ms = time_opencv(img, 6, opt_.reps);
        std::printf("| cv::bilateralFilter d=13 | %.2f |\n\n", opencv_ms);
        std::printf("gradient / OpenCV = %.2f\n\n", gradient_ms / opencv_ms);
    }

    void single(const std::string& name)
    {
        const BenchImage img = make_image(400, 400);
        std::printf("%s, 400x400, 13x13: median of %d = %.2f ms\n", name.c_str(),
                    opt_.reps, time_filter(name, img, 6, opt_.reps));
    }

    void size_scaling()
    {
        std::printf("## gradient filter vs image size, 13x13 window\n\n");
        std::printf("| size | reps | gradient ms | ns/pixel | OpenCV ms "
                    "|\n|---|---:|---:|---:|---:|\n");
        for (int size : {400, 1024, 2048, 4096}) {
            const BenchImage img = make_image(size, size);
            const int reps       = reps_for(double(size) * size);
            const double ms      = time_filter("gradient", img, 6, reps);
            const double cv_ms   = time_opencv(img, 6, reps);
            std::printf("| %d^2 | %d | %.2f | %.1f | %.2f |\n", size, reps, ms,
                        1e6 * ms / (double(size) * size), cv_ms);
        }
        std::printf("\n");
    }

    /// The gradient filter and OpenCV at one width x height: the same pixels
    /// at different widths tell an effect of the row length (a 4096-wide
    /// plane's rows once fell into a few cache sets) from one of the size.
    void one_size(int width, int height)
    {
        const BenchImage img = make_image(width, height);
        const int reps       = reps_for(double(width) * height);
        const double ms      = time_filter("gradient", img, 6, reps);
        std::printf("| %dx%d | %d | %.2f | %.1f | %.2f |\n", width, height, reps, ms,
                    1e6 * ms / (double(width) * height), time_opencv(img, 6, reps));
    }

    void window_scaling()
    {
        const BenchImage img = make_image(400, 400);
        std::printf("## gradient filter vs window, 400x400\n\n");
        std::printf(
            "| radius | window | gradient ms | OpenCV ms |\n|---:|---|---:|---:|\n");
        for (int radius = 2; radius <= 12; radius += 2) {
            const int reps =
                std::max(3, opt_.reps * 36 / ((2 * radius + 1) * (2 * radius + 1)));
            std::printf("| %d | %dx%d | %.2f | %.2f |\n", radius, 2 * radius + 1,
                        2 * radius + 1, time_filter("gradient", img, radius, reps),
                        time_opencv(img, radius, reps));
        }
        std::printf("\n");
    }

private:
    [[noreturn]] static void fail(const std::string& error)
    {
        std::fprintf(stderr, "bench_filters: %s\n", error.c_str());
        std::exit(1);
    }

    Options opt_;
    gk::PluginRegistry registry_;
};

Options parse_options(int argc, char** argv)
{
    Options opt;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--threads" && i + 1 < argc)
            opt.threads = std::atoi(argv[++i]);
        else if (arg == "--reps" && i + 1 < argc)
            opt.reps = std::max(1, std::atoi(argv[++i]));
        else if (arg == "--quick")
            opt.quick = true;
        else if (arg == "--only" && i + 1 < argc)
            opt.only = argv[++i];
        else if (arg == "--plugin-dir" && i + 1 < argc)
            opt.plugin_dir = argv[++i];
        else if (int w = 0, h = 0; arg == "--size" && i + 1 < argc &&
                                   std::sscanf(argv[i + 1], "%dx%d", &w, &h) == 2 &&
                                   w > 0 && h > 0) {
            opt.sizes.emplace_back(w, h);
            ++i;
        } else {
            std::fprintf(stderr,
                         "usage: bench_filters [--threads N] [--reps N] [--quick] "
                         "[--only NAME] [--plugin-dir DIR] [--size WxH]...\n");
            std::exit(2);
        }
    }
    return opt;
}

} // namespace

int main(int argc, char** argv)
{
    const Options opt = parse_options(argc, argv);
    Bench bench(opt);
    bench.print_header();
    if (!opt.only.empty()) {
        bench.single(opt.only);
        return 0;
    }
    if (!opt.sizes.empty()) {
        std::printf("| size | reps | gradient ms | ns/pixel | OpenCV ms |\n"
                    "|---|---:|---:|---:|---:|\n");
        for (const auto& [width, height] : opt.sizes)
            bench.one_size(width, height);
        return 0;
    }
    bench.comparison();
    if (!opt.quick) {
        bench.size_scaling();
        bench.window_scaling();
    }
    return 0;
}
