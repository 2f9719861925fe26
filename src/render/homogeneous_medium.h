// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A box of constant extinction: the analytic reference for the grid medium.
#pragma once

#include "medium.h"

namespace gk {

class HomogeneousMedium {
public:
    HomogeneousMedium(const Box3& box, float sigma_t, const RGB& albedo, float g)
        : box_(box), sigma_t_(sigma_t), albedo_(albedo), phase_(g)
    {
    }

    Box3 bounds() const { return box_; }
    const HGPhaseFunction& phase() const { return phase_; }
    RGB albedo() const { return albedo_; }

    class Sampler {
    public:
        explicit Sampler(const HomogeneousMedium& m) : m_(m) {}
        float sigma_t(const Vec3& p) const
        {
            return m_.box_.intersects(p) ? m_.sigma_t_ : 0.0f;
        }

        /// Lookups along one ray. Callers only ask inside the box, where the
        /// extinction is the constant.
        class Walk {
        public:
            Walk(const HomogeneousMedium& m, const Ray& ray) : m_(m), ray_(ray) {}
            float sigma_t(float) const { return m_.sigma_t_; }

            template <typename F>
            bool for_each_majorant(float t0, float t1, F&& f) const
            {
                return f(MajorantSegment{t0, t1, m_.sigma_t_, m_.sigma_t_});
            }

            /// The surface is the box boundary; the density gradient points
            /// inwards through the face the ray enters.
            bool find_surface(float t0, float, float& t, Vec3& gradient) const
            {
                if (m_.sigma_t_ <= 0) return false;
                t           = t0;
                Vec3 center = m_.box_.center();
                Vec3 half   = m_.box_.size() * 0.5f;
                Vec3 rel    = (ray_.at(t0) - center) / half;
                int axis    = 0;
                for (int a = 1; a < 3; ++a)
                    if (std::abs(rel[a]) > std::abs(rel[axis])) axis = a;
                gradient       = Vec3(0);
                gradient[axis] = rel[axis] > 0 ? -1.0f : 1.0f;
                return true;
            }

        private:
            const HomogeneousMedium& m_;
            Ray ray_;
        };
        Walk along(const Ray& ray) const { return Walk(m_, ray); }

    private:
        const HomogeneousMedium& m_;
    };
    Sampler sampler() const { return Sampler(*this); }

private:
    Box3 box_;
    float sigma_t_;
    RGB albedo_;
    HGPhaseFunction phase_;
};

} // namespace gk
