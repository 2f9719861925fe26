// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkrender's memory estimate (render/memory_estimate.h) against the peak the
// real program reaches: a deep render must stay within what check_memory
// counted for it.
#include <cmath>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "test_support.h"

using namespace gk;

namespace {

struct MemoryFigures {
    double peak_mb = 0, estimate_mb = 0;
};

/// The peak and the estimate --runstats prints after the run `r`.
MemoryFigures runstats_figures(const test::RunResult& r)
{
    INFO(r.output);
    REQUIRE(r.status == 0);
    const size_t peak     = r.output.rfind("peak memory "),
                 estimate = r.output.rfind("estimated ");
    REQUIRE(peak != std::string::npos);
    REQUIRE(estimate != std::string::npos);
    return {std::stod(r.output.substr(peak + 12)),
            std::stod(r.output.substr(estimate + 10))};
}

/// Renders the cloud with deep output at `res` and reads --runstats' figures.
MemoryFigures deep_render_memory(const std::string& res)
{
    const test::RunResult r = test::gkrender(
        "--runstats --no-guides --scene cloud --res " + res +
        " --spp 16 --deep-bins 64 -o " + test::scratch("memory_" + res + ".exr") +
        " --deep " + test::scratch("memory_deep_" + res + ".exr"));
    return runstats_figures(r);
}

/// A 16x16 guided render of a cube of medium (the guides' grid at its most
/// cells) lit by `suns` directional lights of different directions.
MemoryFigures guided_render_memory(int suns)
{
    std::string lights;
    for (int i = 0; i < suns; ++i)
        lights += (i ? ", " : "") + std::string("{\"type\": \"directional\", ") +
                  "\"direction\": [" + std::to_string(std::cos(i)) + ", " +
                  std::to_string(std::sin(i)) + ", -1], \"irradiance\": 0.01}";
    const std::string scene = test::scratch("suns_" + std::to_string(suns) + ".json");
    std::ofstream(scene) << "{\"camera\": {\"resolution\": [16, 16]}, \"medium\": "
                            "{\"type\": \"homogeneous\", \"density\": 0.02}, "
                            "\"lights\": ["
                         << lights << "], \"render\": {\"spp\": 1}}";
    return runstats_figures(test::gkrender("--runstats -q --scene " + scene + " -o " +
                                           test::scratch("suns.exr")));
}

} // namespace

TEST_CASE("a large deep render stays within its memory estimate", "[binary]")
{
#if defined(__SANITIZE_ADDRESS__)
    WARN("skipped under AddressSanitizer: its shadow memory and quarantine are not "
         "the program's");
    return;
#endif
    // The program, its libraries and the medium cost the same at any size:
    // the difference between a small and a large render is what the
    // estimate is about.
    const MemoryFigures small = deep_render_memory("40x30");
    const MemoryFigures large = deep_render_memory("400x300");
    const double measured     = large.peak_mb - small.peak_mb;
    const double estimated    = large.estimate_mb - small.estimate_mb;
    INFO("measured growth " << measured << " MB, estimated " << estimated << " MB");
    CHECK(measured <= estimated);
    CHECK(measured >= 0.5 * estimated);
}

TEST_CASE("the guides' fields of many lights stay within their memory estimate",
          "[binary]")
{
#if defined(__SANITIZE_ADDRESS__)
    WARN("skipped under AddressSanitizer: its shadow memory and quarantine are not "
         "the program's");
    return;
#endif
    // Each direction costs a transmittance field in the sweep and one in the
    // guide field: 300 suns about 600 MB, which check_memory must count.
    const MemoryFigures one  = guided_render_memory(1);
    const MemoryFigures many = guided_render_memory(300);
    const double measured    = many.peak_mb - one.peak_mb;
    const double estimated   = many.estimate_mb - one.estimate_mb;
    INFO("measured growth " << measured << " MB, estimated " << estimated << " MB");
    CHECK(measured <= estimated);
    CHECK(measured >= 0.5 * estimated);
}
