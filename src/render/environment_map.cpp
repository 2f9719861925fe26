// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "environment_map.h"

#include <cmath>
#include <stdexcept>

#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include "common/echo.h"
#include "common/input_file.h"

namespace gk {

using OIIO::Strutil::fmt::format;

namespace {

constexpr double kPiDouble = 3.14159265358979323846;

double mean_rgb(const RGB& c)
{
    return (double(c.x) + c.y + c.z) / 3; // double: finite floats can sum past FLT_MAX
}

/// The convention's direction at polar cos(theta) and azimuth phi.
Vec3 spherical_direction(double cos_theta, double phi)
{
    const double sin_theta = std::sqrt(std::max(0.0, 1 - cos_theta * cos_theta));
    return Vec3(float(sin_theta * std::sin(phi)), float(cos_theta),
                float(-sin_theta * std::cos(phi)));
}

} // namespace

EnvironmentMap::EnvironmentMap(int width, int height, std::vector<RGB> texels)
    : width_(width), height_(height), texels_(std::move(texels))
{
    if (width < 1 || height < 1 || texels_.size() != size_t(width) * size_t(height))
        throw std::invalid_argument(
            format("environment map: {} texels do not make a {}x{} image", texels_.size(),
                   width, height));
    for (size_t i = 0; i < texels_.size(); ++i)
        for (int c = 0; c < 3; ++c)
            if (!(texels_[i][c] >= 0 && std::isfinite(texels_[i][c])))
                throw std::invalid_argument(format(
                    "environment map: pixel ({}, {}) channel {} is {}; radiance must be "
                    "finite and >= 0",
                    i % size_t(width), i / size_t(width), c, texels_[i][c]));

    // In double: near the poles of a tall map, 1 - cos(theta) of a row edge is
    // below float resolution.
    const double pi = kPiDouble;
    row_cos_theta_.resize(size_t(height) + 1);
    for (int y = 0; y <= height; ++y)
        row_cos_theta_[size_t(y)] = std::cos(pi * y / height);
    std::vector<double> row_weights(static_cast<size_t>(height));
    columns_.reserve(size_t(height));
    double total = 0;
    for (int y = 0; y < height; ++y) {
        // cos(a) - cos(b) = 2 sin((a + b) / 2) sin((b - a) / 2), without cancellation.
        const double solid_angle = 2 * pi / width * 2 *
                                   std::sin(pi * (y + 0.5) / height) *
                                   std::sin(pi * 0.5 / height);
        std::vector<double> weights(static_cast<size_t>(width));
        for (int x = 0; x < width; ++x)
            weights[size_t(x)] =
                mean_rgb(texels_[size_t(y) * size_t(width) + size_t(x)]) * solid_angle;
        columns_.emplace_back(weights);
        row_weights[size_t(y)] = columns_.back().total();
        total += row_weights[size_t(y)];
    }
    rows_ = DiscreteDistribution(row_weights);
    // A texel's pdf over the sphere is its probability over its solid angle:
    // mean RGB / total.
    pdf_per_mean_rgb_ = total > 0 ? 1 / total : 0;
}

EnvironmentMap EnvironmentMap::read(const std::string& path)
{
    if (const std::string why = not_a_regular_file(path); !why.empty())
        throw std::runtime_error(
            format("cannot read environment map '{}': it {}", echoed(path), why));
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        throw std::runtime_error(format("cannot read environment map '{}': {}",
                                        echoed(path), OIIO::geterror()));
    const OIIO::ImageSpec& spec = in->spec();
    // At its peak, per texel: the decoded RGB, the texels and the sampling
    // CDF (a double). A map that cannot fit is refused with the figure.
    constexpr double kPeakBytesPerTexel =
        3 * sizeof(float) + sizeof(RGB) + sizeof(double);
    const double bytes = double(spec.width) * double(spec.height) * kPeakBytesPerTexel;
    const double physical =
        double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
    if (physical > 0 && bytes > physical)
        throw std::runtime_error(
            format("environment map '{}' is {}x{}: about {:.1f} GB to sample, and this "
                   "machine has {:.1f} GB; resize it (a sky rarely needs more than "
                   "8192x4096)",
                   echoed(path), spec.width, spec.height, bytes / 1e9, physical / 1e9));
    const int channels = std::min(spec.nchannels, 3);
    std::vector<float> pixels(size_t(spec.width) * size_t(spec.height) *
                              size_t(channels));
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data()))
        throw std::runtime_error(
            format("cannot read environment map '{}': {}", echoed(path), in->geterror()));
    std::vector<RGB> texels(size_t(spec.width) * size_t(spec.height));
    for (size_t i = 0; i < texels.size(); ++i) {
        const float* p = &pixels[i * size_t(channels)];
        texels[i]      = channels == 3 ? RGB(p[0], p[1], p[2]) : RGB(p[0]);
    }
    try {
        return EnvironmentMap(spec.width, spec.height, std::move(texels));
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(format("'{}': {}", echoed(path), e.what()));
    }
}

Vec3 EnvironmentMap::direction(float u, float v)
{
    return spherical_direction(std::cos(kPiDouble * v), 2 * kPiDouble * u);
}

size_t EnvironmentMap::texel_index(const Vec3& w) const
{
    float u = std::atan2(w.x, -w.z) * (0.5f / kPi);
    if (u < 0) u += 1;
    const int x = std::clamp(int(u * float(width_)), 0, width_ - 1);
    // The row by the same cos(theta) edges that sample() draws between, so
    // that a sample and the pdf of where it lands agree (acos would round
    // differently near the poles).
    const auto edge =
        std::partition_point(row_cos_theta_.begin() + 1, row_cos_theta_.end(),
                             [&](double c) { return c >= double(w.y); });
    const int y = std::clamp(int(edge - row_cos_theta_.begin()) - 1, 0, height_ - 1);
    return size_t(y) * size_t(width_) + size_t(x);
}

float EnvironmentMap::texel_pdf(size_t index) const
{
    return float(mean_rgb(texels_[index]) * pdf_per_mean_rgb_);
}

float EnvironmentMap::pdf(const Vec3& w) const
{
    return texel_pdf(texel_index(w));
}

EnvironmentMap::Sample EnvironmentMap::sample(float u1, float u2) const
{
    if (pdf_per_mean_rgb_ <= 0) return {};
    double v_within, u_within;
    const size_t y = rows_.sample(u1, v_within);
    const size_t x = columns_[y].sample(u2, u_within);
    // Uniform over the texel's patch of the sphere: uniform in phi and in
    // cos(theta) between the row's edges.
    const double top = row_cos_theta_[y], bottom = row_cos_theta_[y + 1];
    const double cos_theta = top + v_within * (bottom - top);
    const double phi       = 2 * kPiDouble * (double(x) + u_within) / width_;
    Sample s;
    s.direction = spherical_direction(cos_theta, phi);
    // The pdf of the texel the direction maps to, so that the estimate and
    // the MIS weights of phase-sampled escapes agree at texel borders.
    s.pdf = pdf(s.direction);
    return s;
}

} // namespace gk
