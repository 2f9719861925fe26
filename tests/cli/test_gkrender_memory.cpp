// gkrender's memory estimate (render/memory_estimate.h) against the peak the
// real program reaches: a deep render must stay within what check_memory
// counted for it.
#include <string>

#include <catch2/catch.hpp>

#include "test_support.h"

using namespace gk;

namespace {

struct MemoryFigures {
    double peak_mb = 0, estimate_mb = 0;
};

/// Renders the cloud with deep output at `res` and reads --runstats' figures.
MemoryFigures deep_render_memory(const std::string& res)
{
    const test::RunResult r = test::gkrender(
        "--runstats --scene cloud --res " + res + " --spp 16 --deep-bins 64 -o " +
        test::scratch("memory_" + res + ".exr") + " --deep " +
        test::scratch("memory_deep_" + res + ".exr"));
    INFO(r.output);
    REQUIRE(r.status == 0);
    const size_t peak     = r.output.rfind("peak memory "),
                 estimate = r.output.rfind("estimated ");
    REQUIRE(peak != std::string::npos);
    REQUIRE(estimate != std::string::npos);
    return {std::stod(r.output.substr(peak + 12)),
            std::stod(r.output.substr(estimate + 10))};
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
