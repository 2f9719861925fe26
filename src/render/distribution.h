// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A discrete distribution sampled by inverting its CDF (pbrt-v4's
// PiecewiseConstant1D, restricted to the discrete part). None of our
// dependencies offers one: OIIO and OpenVDB have no sampling distributions.
#pragma once

#include <algorithm>
#include <cassert>
#include <vector>

namespace gk {

class DiscreteDistribution {
public:
    DiscreteDistribution() = default;
    /// `weights` must be >= 0. If all are zero, total() is 0 and sample()
    /// must not be called.
    explicit DiscreteDistribution(const std::vector<double>& weights)
        : cdf_(weights.size() + 1, 0.0)
    {
        for (size_t i = 0; i < weights.size(); ++i)
            cdf_[i + 1] = cdf_[i] + weights[i];
        total_ = cdf_.back();
        if (total_ > 0)
            for (double& c : cdf_)
                c /= total_;
        // u near 1 may round past the last interval of non-zero probability.
        for (size_t i = 0; i < weights.size(); ++i)
            if (weights[i] > 0) last_positive_ = i;
    }

    /// Sum of the weights.
    double total() const { return total_; }
    double pmf(size_t i) const { return cdf_[i + 1] - cdf_[i]; }

    /// The index whose CDF interval holds u in [0, 1), and u rescaled to [0, 1)
    /// within that interval (so one uniform can go on to sample inside it).
    /// Never returns an index of zero probability. Requires total() > 0.
    size_t sample(double u, double& u_within) const
    {
        assert(total_ > 0);
        u = std::clamp(u, 0.0, 1.0);
        // The first i with cdf_[i + 1] > u: intervals of zero width are skipped.
        size_t i =
            size_t(std::upper_bound(cdf_.begin() + 1, cdf_.end(), u) - cdf_.begin()) - 1;
        i              = std::min(i, last_positive_);
        const double p = pmf(i);
        // p can round to 0 for a weight below total * 2^-53.
        u_within = p > 0 ? std::clamp((u - cdf_[i]) / p, 0.0, 1.0) : 0.5;
        return i;
    }

private:
    std::vector<double> cdf_;
    double total_         = 0;
    size_t last_positive_ = 0;
};

} // namespace gk
