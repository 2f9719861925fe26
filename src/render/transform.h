// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Affine transforms for placing a medium and a camera in the world: a 3x4
// matrix acting on column vectors (p' = A p + t), the convention of Blender's
// matrix_world and of pbrt's Transform, read from scene files as a 4x4
// row-major matrix or as translate / rotate / scale.
#pragma once

#include <array>

#include "geometry.h"

namespace gk {

struct Affine {
    // Rows of the 3x4 matrix: m[r] = (a_r0, a_r1, a_r2, t_r).
    std::array<std::array<float, 4>, 3> m{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};

    Vec3 point(const Vec3& p) const { return direction(p) + translation(); }
    Vec3 direction(const Vec3& d) const
    {
        return Vec3(m[0][0] * d.x + m[0][1] * d.y + m[0][2] * d.z,
                    m[1][0] * d.x + m[1][1] * d.y + m[1][2] * d.z,
                    m[2][0] * d.x + m[2][1] * d.y + m[2][2] * d.z);
    }
    Vec3 column(int c) const { return Vec3(m[0][c], m[1][c], m[2][c]); }
    Vec3 translation() const { return column(3); }
    float determinant() const { return column(0) ^ (column(1) % column(2)); }

    /// The inverse map. Requires determinant() != 0 (the scene reader checks).
    Affine inverse() const
    {
        const Vec3 c0 = column(0), c1 = column(1), c2 = column(2);
        const float inv_det = 1.0f / determinant();
        // The rows of the inverse 3x3 are the cross products of its columns.
        const Vec3 rows[3] = {(c1 % c2) * inv_det, (c2 % c0) * inv_det,
                              (c0 % c1) * inv_det};
        Affine out;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                out.m[size_t(r)][size_t(c)] = rows[r][c];
        const Vec3 t = out.direction(translation());
        for (int r = 0; r < 3; ++r)
            out.m[size_t(r)][3] = -t[r];
        return out;
    }

    /// this * other: `other` first, then this.
    Affine operator*(const Affine& other) const
    {
        Affine out;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) {
                float v = c == 3 ? m[r][3] : 0.0f;
                for (int k = 0; k < 3; ++k)
                    v += m[r][k] * other.m[k][c];
                out.m[r][c] = v;
            }
        return out;
    }

    static Affine translate(const Vec3& t)
    {
        Affine a;
        for (int r = 0; r < 3; ++r)
            a.m[size_t(r)][3] = t[r];
        return a;
    }
    static Affine scale(const Vec3& s)
    {
        Affine a;
        for (int r = 0; r < 3; ++r)
            a.m[size_t(r)][size_t(r)] = s[r];
        return a;
    }
    /// A rotation by `degrees` about the x (0), y (1) or z (2) axis,
    /// counter-clockwise looking down the axis.
    static Affine rotate(int axis, float degrees)
    {
        const float r = degrees * kPi / 180.0f, c = std::cos(r), s = std::sin(r);
        const int i = (axis + 1) % 3, j = (axis + 2) % 3;
        Affine a;
        a.m[size_t(i)][size_t(i)] = c;
        a.m[size_t(i)][size_t(j)] = -s;
        a.m[size_t(j)][size_t(i)] = s;
        a.m[size_t(j)][size_t(j)] = c;
        return a;
    }
    /// translate * Rz * Ry * Rx * scale: Blender's default XYZ Euler order,
    /// so that an object's location, rotation_euler and scale carry over.
    static Affine from_trs(const Vec3& translation, const Vec3& rotation_degrees,
                           const Vec3& scale_factors)
    {
        return translate(translation) * rotate(2, rotation_degrees.z) *
               rotate(1, rotation_degrees.y) * rotate(0, rotation_degrees.x) *
               scale(scale_factors);
    }
};

} // namespace gk
