// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A lat-long environment map: radiance from every direction, read from an
// image (EXR, or anything OIIO reads), piecewise constant per texel.
//
// Convention (Mitsuba 3's `envmap`, +Y up): the light arriving against
// direction w (w points from the scene towards the sky) is at
//   u = atan2(w.x, -w.z) / 2pi  (wrapped to [0, 1), left to right)
//   v = acos(w.y) / pi          (0 at the top row = straight up)
// so the left and right edges meet along -Z, the image centre is +Z and
// u = 0.25 is +X.
//
// Importance sampling draws a texel with probability proportional to its mean
// RGB times its solid angle, then a direction uniformly over the texel's patch
// of the sphere: the pdf is proportional to the (piecewise constant) radiance,
// with no singularity at the poles.
#pragma once

#include <string>
#include <vector>

#include "distribution.h"
#include "geometry.h"

namespace gk {

class EnvironmentMap {
public:
    /// `texels` are width * height RGB values, row 0 at the top; all must be
    /// finite and >= 0 (throws std::invalid_argument naming the first bad one).
    EnvironmentMap(int width, int height, std::vector<RGB> texels);

    /// Reads a lat-long image with OIIO (its first three channels; one
    /// channel is grey). Throws std::runtime_error naming the file.
    static EnvironmentMap read(const std::string& path);

    int width() const { return width_; }
    int height() const { return height_; }

    RGB eval(const Vec3& w) const { return texels_[texel_index(w)]; }

    struct Sample {
        Vec3 direction{0};
        float pdf = 0; // solid angle; 0 when the map is black
    };
    Sample sample(float u1, float u2) const;
    float pdf(const Vec3& w) const;

    /// The direction at texture coordinates (u, v) in [0, 1]^2.
    static Vec3 direction(float u, float v);

private:
    size_t texel_index(const Vec3& w) const;
    float texel_pdf(size_t index) const;

    int width_, height_;
    std::vector<RGB> texels_;
    // cos(theta) at the top edge of each row, then the bottom edge of the last.
    std::vector<double> row_cos_theta_;
    DiscreteDistribution rows_;                 // marginal: the sum of a row's weights
    std::vector<DiscreteDistribution> columns_; // per row: conditional over the columns
    double pdf_per_mean_rgb_ = 0; // 1 / total weight; 0 when the map is black
};

} // namespace gk
