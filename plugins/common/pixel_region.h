// The part of the image whose result the host uses (gkd_filter_job's
// region): the window drivers compute only the rows and blocks it needs.
#pragma once

#include <algorithm>
#include <cstddef>

#include <gkdenoise/filter_plugin.h>

namespace gkf {

/// Columns [x_begin, x_end) of rows [y_begin, y_end).
struct PixelRegion {
    int x_begin = 0, y_begin = 0, x_end = 0, y_end = 0;

    static PixelRegion whole(int width, int height) { return {0, 0, width, height}; }

    /// This region and `margin` pixels around it, within a width x height image.
    PixelRegion grown(int margin, int width, int height) const
    {
        return {std::max(0, x_begin - margin), std::max(0, y_begin - margin),
                std::min(width, x_end + margin), std::min(height, y_end + margin)};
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
    return r.x_begin < r.x_end && r.y_begin < r.y_end ? r : whole;
}

} // namespace gkf
