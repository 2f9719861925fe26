// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The part of the image whose result the host uses (gkd_filter_job's
// region and region_pixels): the window drivers compute only the rows and
// blocks it needs.
#pragma once

#include <algorithm>
#include <cstddef>

#include <gkdenoise/filter_plugin.h>

namespace gkf {

/// Columns [x_begin, x_end) of rows [y_begin, y_end) and, if `used` is set,
/// only those of its pixels whose byte there is nonzero.
struct PixelRegion {
    int x_begin = 0, y_begin = 0, x_end = 0, y_end = 0;
    /// A bit per pixel of the whole image (gkd_filter_job's region_pixels),
    /// rows `row_bytes` apart; null: every pixel of the box.
    const unsigned char* used = nullptr;
    size_t row_bytes          = 0;

    static PixelRegion whole(int width, int height) { return {0, 0, width, height}; }

    /// The box of this region and `margin` pixels around it, within a width
    /// x height image: every pixel of it, whatever `used` says.
    PixelRegion grown(int margin, int width, int height) const
    {
        return {std::max(0, x_begin - margin), std::max(0, y_begin - margin),
                std::min(width, x_end + margin), std::min(height, y_end + margin)};
    }

    /// Whether any pixel of columns [x0, x1) of row y is in the region.
    bool any_used(int x0, int x1, int y) const
    {
        if (y < y_begin || y >= y_end) return false;
        x0 = std::max(x0, x_begin);
        x1 = std::min(x1, x_end);
        if (x0 >= x1) return false;
        if (!used) return true;
        const unsigned char* row = used + size_t(y) * row_bytes;
        for (int x = x0; x < x1; ++x)
            if (row[x / 8] & (1u << (x % 8))) return true;
        return false;
    }
};

/// The job's region, clipped to its image; the whole image for a job from a
/// host that predates the region fields.
inline PixelRegion job_region(const gkd_filter_job* job)
{
    const PixelRegion whole = PixelRegion::whole(job->width, job->height);
    if (job->struct_size < offsetof(gkd_filter_job, region_y_end) + sizeof(int))
        return whole;
    PixelRegion r{std::max(0, job->region_x_begin), std::max(0, job->region_y_begin),
                  std::min(job->width, job->region_x_end),
                  std::min(job->height, job->region_y_end)};
    if (!(r.x_begin < r.x_end && r.y_begin < r.y_end)) return whole;
    if (job->struct_size >=
        offsetof(gkd_filter_job, region_pixels) + sizeof(job->region_pixels)) {
        r.used      = job->region_pixels;
        r.row_bytes = (size_t(job->width) + 7) / 8;
    }
    return r;
}

} // namespace gkf
