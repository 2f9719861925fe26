// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/color.h"

#include <cmath>
#include <cstdlib>
#include <mutex>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include "common/echo.h"
#include "common/input_file.h"
#include "common/parallel_chunks.h"
#include "common/spelling.h"

namespace gk {

using OIIO::Strutil::fmt::format;

namespace {

constexpr double kDelta = 6.0 / 29.0;

// CIE f(t): cube root above delta^3, the tangent line below it. std::cbrt
// rather than pow(t, 1/3) because it is exact on large HDR values.
inline double lab_f(double t)
{
    return t > kDelta * kDelta * kDelta ? std::cbrt(t)
                                        : t / (3.0 * kDelta * kDelta) + 4.0 / 29.0;
}

inline double lab_f_inverse(double t)
{
    return t > kDelta ? t * t * t : 3.0 * kDelta * kDelta * (t - 4.0 / 29.0);
}

void xyz_to_lab_serial(float* xyz, size_t npixels)
{
    for (size_t i = 0; i < npixels; ++i) {
        float* p  = xyz + 3 * i;
        double fx = lab_f(p[0] / kD65WhiteX);
        double fy = lab_f(p[1] / kD65WhiteY);
        double fz = lab_f(p[2] / kD65WhiteZ);
        p[0]      = float(116.0 * fy - 16.0);
        p[1]      = float(500.0 * (fx - fy));
        p[2]      = float(200.0 * (fy - fz));
    }
}

void lab_to_xyz_serial(float* lab, size_t npixels)
{
    for (size_t i = 0; i < npixels; ++i) {
        float* p  = lab + 3 * i;
        double fy = (p[0] + 16.0) / 116.0;
        double fx = fy + p[1] / 500.0;
        double fz = fy - p[2] / 200.0;
        p[0]      = float(kD65WhiteX * lab_f_inverse(fx));
        p[1]      = float(kD65WhiteY * lab_f_inverse(fy));
        p[2]      = float(kD65WhiteZ * lab_f_inverse(fz));
    }
}

/// Runs `fn(y0, y1)` on bands of rows in parallel, on OIIO's pool (which
/// --threads bounds). An OCIO error in any band fails the whole call.
template <class BandFn>
bool for_each_band(long height, std::string& error, BandFn&& fn)
{
    std::mutex error_mutex;
    bool failed = false;
    // Nothing may leave a band: the pool would drop it, and the band with it.
    auto record = [&](const char* what) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!failed) error = format("OpenColorIO: {}", what);
        failed = true;
    };
    parallel_chunks(0, height, [&](int64_t y0, int64_t y1) {
        try {
            fn(long(y0), long(y1));
        } catch (const std::exception& e) {
            record(e.what());
        } catch (...) {
            record("unknown error");
        }
    });
    return !failed;
}

} // namespace

void xyz_to_lab(float* xyz, size_t npixels)
{
    parallel_chunks(0, int64_t(npixels), [xyz](int64_t i0, int64_t i1) {
        xyz_to_lab_serial(xyz + 3 * i0, size_t(i1 - i0));
    });
}

void lab_to_xyz(float* lab, size_t npixels)
{
    parallel_chunks(0, int64_t(npixels), [lab](int64_t i0, int64_t i1) {
        lab_to_xyz_serial(lab + 3 * i0, size_t(i1 - i0));
    });
}

void ColorConversion::apply_rows(float* pixels, long width, long y0, long y1,
                                 int nchannels) const
{
    OCIO::PackedImageDesc desc(pixels + size_t(y0) * width * nchannels, width, y1 - y0,
                               nchannels);
    processor_->apply(desc);
}

std::string ColorContext::choose_config_path(const std::string& explicit_path)
{
    if (!explicit_path.empty()) return explicit_path;
    if (const char* env = std::getenv("OCIO"); env && *env) return env;
    std::string bindir =
        OIIO::Filesystem::parent_path(OIIO::Sysutil::this_program_path());
    return bindir + "/../share/gkdenoise/ocio/config.ocio";
}

std::unique_ptr<ColorContext> ColorContext::load(const std::string& path,
                                                 std::string& error)
{
    if (const std::string why = not_a_regular_file(path); !why.empty()) {
        error = format("OCIO config '{}' {}; pass --colorconfig FILE or set $OCIO",
                       echoed(path), why);
        return nullptr;
    }
    auto ctx = std::make_unique<ColorContext>();
    try {
        ctx->config_ = OCIO::Config::CreateFromFile(path.c_str());
        ctx->config_->validate();
    } catch (const OCIO::Exception& e) {
        error = format("cannot use OCIO config '{}': {}", path, e.what());
        return nullptr;
    }
    ctx->path_ = path;
    return ctx;
}

std::vector<std::string> ColorContext::colorspace_names() const
{
    std::vector<std::string> names;
    for (int i = 0; i < config_->getNumColorSpaces(); ++i)
        names.emplace_back(config_->getColorSpaceNameByIndex(i));
    return names;
}

bool ColorContext::has_colorspace(const std::string& name) const
{
    // getColorSpace also resolves roles and aliases, as OCIO applications do.
    return !name.empty() && config_->getColorSpace(name.c_str()) != nullptr;
}

bool ColorContext::image_colorspace(const std::string& from_modifier,
                                    const std::string& from_file, std::string& space,
                                    std::string& error) const
{
    std::string origin;
    if (!from_modifier.empty()) {
        space  = from_modifier;
        origin = "colorspace= modifier";
    } else if (!from_file.empty() && !OIIO::Strutil::iequals(from_file, "linear")) {
        space  = from_file;
        origin = "file's oiio:ColorSpace";
    } else {
        // OIIO's EXR reader labels every file "Linear" (EXR cannot store
        // oiio:ColorSpace): linear, primaries unknown, i.e. scene_linear.
        space  = OCIO::ROLE_SCENE_LINEAR;
        origin = "scene_linear role";
    }
    if (has_colorspace(space)) return true;
    error = format(
        "colour space '{}' (from the {}) is not in OCIO config '{}'{} (known: {}); "
        "pass --denoise:colorspace=NAME",
        space, origin, path_, did_you_mean(space, colorspace_names()),
        OIIO::Strutil::join(colorspace_names(), ", "));
    return false;
}

bool ColorContext::xyz_colorspace(const std::string& from_modifier, std::string& space,
                                  std::string& error) const
{
    if (config_->hasRole(OCIO::ROLE_INTERCHANGE_DISPLAY)) {
        space = OCIO::ROLE_INTERCHANGE_DISPLAY;
        return true;
    }
    if (!from_modifier.empty() && has_colorspace(from_modifier)) {
        space = from_modifier;
        return true;
    }
    error = format("OCIO config '{}' has no role '{}'{}; either add that role naming its "
                   "CIE XYZ D65 colour space, or pass --denoise:xyz=NAME (known: {})",
                   path_, OCIO::ROLE_INTERCHANGE_DISPLAY,
                   from_modifier.empty()
                       ? ""
                       : format(" and xyz='{}' is not one of its colour "
                                "spaces{}",
                                from_modifier,
                                did_you_mean(from_modifier, colorspace_names())),
                   OIIO::Strutil::join(colorspace_names(), ", "));
    return false;
}

bool ColorContext::conversion(const std::string& from, const std::string& to,
                              ColorConversion& out, std::string& error) const
{
    try {
        out.processor_ = config_->getProcessor(from.c_str(), to.c_str())
                             ->getOptimizedCPUProcessor(OCIO::OPTIMIZATION_DEFAULT);
    } catch (const OCIO::Exception& e) {
        error = format("OpenColorIO cannot convert '{}' to '{}': {}", from, to, e.what());
        return false;
    }
    return true;
}

// OCIO's CPU processor is thread-safe but runs on the calling thread: both
// conversions run it on bands of rows in parallel, each band going through
// the Lab formula while it is still in cache.
bool rgb_to_lab(const ColorContext& ctx, const std::string& space,
                const std::string& xyz_space, float* pixels, long width, long height,
                std::string& error)
{
    ColorConversion to_xyz;
    if (!ctx.conversion(space, xyz_space, to_xyz, error)) return false;
    return for_each_band(height, error, [&](long y0, long y1) {
        to_xyz.apply_rows(pixels, width, y0, y1, 3);
        xyz_to_lab_serial(pixels + size_t(y0) * width * 3, size_t(y1 - y0) * width);
    });
}

bool lab_to_rgb(const ColorContext& ctx, const std::string& space,
                const std::string& xyz_space, float* pixels, long width, long height,
                std::string& error)
{
    ColorConversion from_xyz;
    if (!ctx.conversion(xyz_space, space, from_xyz, error)) return false;
    return for_each_band(height, error, [&](long y0, long y1) {
        lab_to_xyz_serial(pixels + size_t(y0) * width * 3, size_t(y1 - y0) * width);
        from_xyz.apply_rows(pixels, width, y0, y1, 3);
    });
}

} // namespace gk
