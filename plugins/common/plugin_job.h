// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// What every filter plugin's `run` does around its kernel: parameter access,
// the window-size check, and turning failures into job->error, because no C++
// exception may cross the C ABI.
#pragma once

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <exception>

#include <gkdenoise/filter_plugin.h>

namespace gkf {

/// Help paragraph on border handling, shared by every window filter.
#define GKF_BORDER_HELP                                                                  \
    "Border: near the image edge the window is clipped to the image and the "            \
    "weights renormalise over the pixels inside it; nothing is mirrored or "             \
    "extended. A window larger than the image is an error."

/// A parameter's descriptor (struct_size set, the rest as given).
constexpr gkd_param_desc param(const char* name, gkd_param_type type,
                               double default_value, double min_value, double max_value,
                               bool min_exclusive, const char* help)
{
    return {sizeof(gkd_param_desc), name, type, default_value, min_value, max_value,
            min_exclusive ? 1 : 0,  help};
}

/// The `radius` parameter every window filter declares first.
constexpr gkd_param_desc radius_param()
{
    return param("radius", GKD_PARAM_INT, 6.0, 1.0, 32.0, false,
                 "window half-width n: the window is (2n+1)x(2n+1) pixels (6 = 13x13)");
}

/// The domain (spatial) sigma of a bilateral-type filter.
constexpr gkd_param_desc sigma_d_param(double default_pixels)
{
    return param("sigma_d", GKD_PARAM_FLOAT, default_pixels, 0.0, 64.0, true,
                 "domain sigma: spatial Gaussian, in pixels");
}

/// The range sigma of a bilateral-type filter. Lab distances are at most a
/// few hundred, so 1e6 is as good as infinity (a plain Gaussian blur).
constexpr gkd_param_desc sigma_l_param(double default_delta_e)
{
    return param("sigma_l", GKD_PARAM_FLOAT, default_delta_e, 0.0, 1e6, true,
                 "range sigma: Gaussian of the Lab distance Delta E*ab, in L* units");
}

/// A layer the plugin reads or writes (see the list in filter_plugin.h).
constexpr gkd_layer_desc layer(const char* name, int channels, int flags = 0)
{
    return {sizeof(gkd_layer_desc), name, channels, flags};
}

/// What the paper's four filters read and write: the indirect light in Lab.
constexpr gkd_layer_desc kLabLayer[] = {layer("indirect_lab", 3)};

constexpr bool same_name(const char* a, const char* b)
{
    while (*a && *a == *b)
        ++a, ++b;
    return *a == *b;
}

/// For static_assert: the parameter at `index` of `params` is `name`, so an
/// enum of parameter indices cannot drift from the table.
template <size_t N>
constexpr bool param_at(const gkd_param_desc (&params)[N], size_t index, const char* name)
{
    return index < N && same_name(params[index].name, name);
}

/// The descriptor of a plugin, its table sizes taken from the tables.
template <size_t NP, size_t NI, size_t NO>
constexpr gkd_filter_plugin
describe_plugin(const char* name, const char* summary, const char* help,
                const gkd_param_desc (&params)[NP], const gkd_layer_desc (&inputs)[NI],
                const gkd_layer_desc (&outputs)[NO], int flags,
                int (*run)(const gkd_filter_job*))
{
    return {sizeof(gkd_filter_plugin),
            GKD_FILTER_API_VERSION,
            name,
            summary,
            help,
            int(NP),
            params,
            int(NI),
            inputs,
            int(NO),
            outputs,
            flags,
            run};
}

/// The pixels of input `index` (descriptor order); null for an absent optional one.
/// Layer arrays are walked by their elements' struct_size (filter_plugin.h),
/// so a host with a larger gkd_layer still works.
inline const gkd_layer& layer_at(const gkd_layer* layers, int index)
{
    const size_t stride = layers[0].struct_size;
    return *reinterpret_cast<const gkd_layer*>(reinterpret_cast<const char*>(layers) +
                                               size_t(index) * stride);
}

inline const float* input_pixels(const gkd_filter_job* job, int index)
{
    return layer_at(job->inputs, index).pixels;
}

/// The pixels of output `index` (descriptor order).
inline float* output_pixels(const gkd_filter_job* job, int index)
{
    return layer_at(job->outputs, index).pixels;
}

/// Reports progress; true when the host asks the plugin to stop.
inline bool cancelled(const gkd_filter_job* job, double fraction)
{
    return job->progress && job->progress(job->progress_context, fraction) != 0;
}

/// Writes a printf-style message into job->error and returns 1, so that
/// `return fail(job, ...)` is the whole error path.
inline int fail(const gkd_filter_job* job, const char* format, ...)
{
    if (job->error && job->error_size > 0) {
        va_list args;
        va_start(args, format);
        std::vsnprintf(job->error, job->error_size, format, args);
        va_end(args);
    }
    return GKD_RUN_FAILED;
}

/// The issue asks for a window larger than the image to be refused rather
/// than silently clipped to (almost) nothing.
inline bool window_fits(const gkd_filter_job* job, int radius)
{
    const int side = 2 * radius + 1;
    return side <= job->width && side <= job->height;
}

inline int fail_window_too_large(const gkd_filter_job* job, const char* filter,
                                 int radius)
{
    const int largest = (std::min(job->width, job->height) - 1) / 2;
    return fail(job,
                "%s: radius=%d gives a %dx%d window, larger than the %dx%d image; "
                "use radius=%d or less",
                filter, radius, 2 * radius + 1, 2 * radius + 1, job->width, job->height,
                largest);
}

/// Every window filter declares radius_param() first, so params[0] is n.
inline int window_radius(const gkd_filter_job* job)
{
    return int(job->params[0]);
}

/// Checks the window against the image, then runs `body(radius)` (returning 0
/// or the result of fail()), converting any exception -- in practice
/// std::bad_alloc on a huge image -- into job->error.
template <class Body>
int run_window_filter(const gkd_filter_job* job, const char* filter, const Body& body)
{
    const int radius = window_radius(job);
    if (!window_fits(job, radius)) return fail_window_too_large(job, filter, radius);
    try {
        return body(radius);
    } catch (const std::exception& e) {
        return fail(job, "%s: %s", filter, e.what());
    } catch (...) {
        return fail(job, "%s: unknown failure", filter);
    }
}

} // namespace gkf
