// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include <catch2/catch.hpp>

#include "render/phase.h"
#include "render/rng.h"

using namespace gk;

namespace {

/// Analytic CDF of HG in mu = cos(theta), for the chi-square bins.
double hg_cdf(double g, double mu)
{
    if (std::abs(g) < 1e-3) return 0.5 * (mu + 1);
    double a = (1 - g * g) / (2 * g);
    return a * (1 / std::sqrt(1 + g * g - 2 * g * mu) - 1 / (1 + g));
}

} // namespace

TEST_CASE("the Henyey-Greenstein pdf integrates to one over the sphere")
{
    for (float g : {-0.8f, -0.3f, 0.0f, 0.6f, 0.95f}) {
        HGPhaseFunction hg(g);
        const int n = 200000;
        double sum  = 0;
        for (int i = 0; i < n; ++i) {
            double mu = -1 + (i + 0.5) * 2.0 / n;
            sum += hg.eval_cos(float(mu)) * 2.0 / n;
        }
        INFO("g = " << g);
        REQUIRE(2 * kPi * sum == Approx(1.0).epsilon(1e-3));
    }
}

TEST_CASE("Henyey-Greenstein samples follow the pdf (chi-square over cos theta)")
{
    const Vec3 wo(0, 0, -1); // propagation along +z
    for (float g : {-0.5f, 0.0f, 0.6f, 0.9f}) {
        HGPhaseFunction hg(g);
        const int bins = 20, n = 100000;
        std::vector<int> counts(bins, 0);
        Rng rng(1, uint64_t(1000 * (g + 1)));
        double mean_cos = 0;
        for (int i = 0; i < n; ++i) {
            PhaseSample s = hg.sample(wo, rng.uniform(), rng.uniform());
            REQUIRE(s.wi.length() == Approx(1.0f).epsilon(1e-4));
            REQUIRE(s.pdf == Approx(hg.pdf(wo, s.wi)).epsilon(1e-3));
            float mu = s.wi.z;
            mean_cos += mu;
            counts[std::clamp(int((mu + 1) * 0.5f * bins), 0, bins - 1)]++;
        }
        double chi2 = 0;
        for (int b = 0; b < bins; ++b) {
            double expected = n * (hg_cdf(g, -1 + 2.0 * (b + 1) / bins) -
                                   hg_cdf(g, -1 + 2.0 * b / bins));
            chi2 += (counts[b] - expected) * (counts[b] - expected) / expected;
        }
        INFO("g = " << g << " chi2 = " << chi2);
        // 19 degrees of freedom: P(chi2 > 43.8) = 0.001.
        REQUIRE(chi2 < 43.8);
        // The mean cosine of HG is g.
        REQUIRE(mean_cos / n == Approx(g).margin(0.01));
    }
}

TEST_CASE("positive g scatters forward")
{
    HGPhaseFunction hg(0.7f);
    Vec3 wo(0, 0, -1); // travelling along +z
    REQUIRE(hg.eval(wo, Vec3(0, 0, 1)) > 10 * hg.eval(wo, Vec3(0, 0, -1)));
}
