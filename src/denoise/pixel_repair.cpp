// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/pixel_repair.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "common/parallel_chunks.h"

namespace gk {

namespace {

/// Whether `holds(begin, end)` is true of every chunk of [0, count), checked
/// on OIIO's pool (which --threads bounds); chunks after a failed one stop
/// early.
template <class Holds>
bool holds_everywhere(size_t count, const Holds& holds)
{
    std::atomic<bool> failed{false};
    parallel_chunks(0, int64_t(count), [&](int64_t i0, int64_t i1) {
        if (!failed.load(std::memory_order_relaxed) && !holds(size_t(i0), size_t(i1)))
            failed.store(true, std::memory_order_relaxed);
    });
    return !failed.load();
}

/// normalise_directions of one 3-vector.
void normalise_direction(float* v)
{
    const double len =
        std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2]);
    const double scale = (std::isfinite(len) && len > 1e-12) ? 1.0 / len : 0.0;
    for (int c = 0; c < 3; ++c)
        v[c] = float(v[c] * scale);
}

} // namespace

bool all_finite(const float* values, size_t count)
{
    return holds_everywhere(count, [values](size_t i0, size_t i1) {
        return std::all_of(values + i0, values + i1,
                           [](float v) { return std::isfinite(v); });
    });
}

NonFiniteReport repair_nonfinite(float* pixels3, int width, int height, int xorigin,
                                 int yorigin)
{
    if (all_finite(pixels3, 3 * size_t(width) * height)) return {};
    auto finite = [&](int x, int y) {
        const float* p = pixels3 + 3 * (size_t(y) * width + x);
        return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    };
    NonFiniteReport report;
    std::vector<std::pair<size_t, std::array<float, 3>>> repairs;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            if (finite(x, y)) continue;
            if (report.count++ == 0) {
                report.first_x = x + xorigin;
                report.first_y = y + yorigin;
            }
            std::array<float, 3> sum = {0, 0, 0};
            int n                    = 0;
            for (int ny = std::max(0, y - 1); ny <= std::min(height - 1, y + 1); ++ny)
                for (int nx = std::max(0, x - 1); nx <= std::min(width - 1, x + 1); ++nx)
                    if (finite(nx, ny)) {
                        for (int c = 0; c < 3; ++c)
                            sum[c] += pixels3[3 * (size_t(ny) * width + nx) + c];
                        ++n;
                    }
            for (float& s : sum)
                s = n ? s / n : 0.0f;
            repairs.emplace_back(size_t(y) * width + x, sum);
        }
    for (const auto& [index, value] : repairs)
        std::copy(value.begin(), value.end(), pixels3 + 3 * index);
    return report;
}

void normalise_directions(float* v, size_t count)
{
    parallel_chunks(0, int64_t(count), [v](int64_t i0, int64_t i1) {
        for (int64_t i = i0; i < i1; ++i)
            normalise_direction(v + 3 * i);
    });
}

bool directions_normalised(const float* v, size_t count)
{
    return holds_everywhere(count, [v](size_t i0, size_t i1) {
        for (size_t i = i0; i < i1; ++i) {
            float unit[3] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
            normalise_direction(unit);
            if (std::memcmp(unit, v + 3 * i, sizeof unit) != 0) return false;
        }
        return true;
    });
}

} // namespace gk
