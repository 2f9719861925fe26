// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Colour for the denoiser: which OCIO config, which colour spaces, whole-buffer
// OCIO conversions, and the exact CIE XYZ <-> L*a*b* formula.
//
// This is the one place that talks to OpenColorIO; every OCIO::Exception is
// turned into an error string here and goes no further.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <OpenColorIO/OpenColorIO.h>

namespace gk {

namespace OCIO = OCIO_NAMESPACE;

/// The D65 white the Lab formula is relative to: the Rec.709/sRGB white point
/// (x, y) = (0.3127, 0.3290) with Y = 1. This is what the OCIO built-in
/// Rec.709 -> XYZ matrices map RGB (1,1,1) to, so linear white is exactly
/// L* = 100, a* = b* = 0 (ASTM E308's tabulated 0.95047/1.08883 is not).
constexpr double kD65WhiteX = 0.3127 / 0.3290;
constexpr double kD65WhiteY = 1.0;
constexpr double kD65WhiteZ = (1.0 - 0.3127 - 0.3290) / 0.3290;

/// Interleaved XYZ -> L*a*b* in place, exact CIE formula (cube root above
/// (6/29)^3, linear segment below, no clamping, so HDR values above 1 give
/// L* above 100 and stay invertible).
void xyz_to_lab(float* xyz, size_t npixels);
/// The exact inverse of xyz_to_lab.
void lab_to_xyz(float* lab, size_t npixels);

/// One OCIO conversion between two named colour spaces, built once and
/// applied to interleaved float images by bands of rows.
class ColorConversion {
public:
    bool valid() const { return bool(processor_); }
    /// Converts rows [y0, y1) of `pixels`, an interleaved image of `width`
    /// pixels a row and `nchannels` floats a pixel: the first three channels
    /// of each pixel, the rest left alone. Throws OCIO::Exception.
    /// Thread-safe, so bands of one image can run in parallel.
    void apply_rows(float* pixels, long width, long y0, long y1, int nchannels) const;

private:
    friend class ColorContext;
    OCIO::ConstCPUProcessorRcPtr processor_;
};

/// A loaded OCIO config and the questions the denoiser asks it.
class ColorContext {
public:
    /// The config file to use: `explicit_path` (from --colorconfig) if
    /// given, else $OCIO, else the config shipped at
    /// <dir of executable>/../share/gkdenoise/ocio/config.ocio.
    static std::string choose_config_path(const std::string& explicit_path);

    /// Loads and validates the config at `path`; null with `error` on failure.
    static std::unique_ptr<ColorContext> load(const std::string& path,
                                              std::string& error);

    const std::string& path() const { return path_; }
    const OCIO::ConstConfigRcPtr& config() const { return config_; }
    std::vector<std::string> colorspace_names() const;
    bool has_colorspace(const std::string& name) const;

    /// The image's colour space: `from_modifier` if given, else
    /// `from_file` (the file's oiio:ColorSpace), else the scene_linear role.
    /// Fails with a message naming the known spaces if the result is unknown.
    bool image_colorspace(const std::string& from_modifier, const std::string& from_file,
                          std::string& space, std::string& error) const;

    /// The CIE XYZ D65 space: the cie_xyz_d65_interchange role if the config
    /// has it, else `from_modifier` (the xyz= modifier), else an error that
    /// explains both ways.
    bool xyz_colorspace(const std::string& from_modifier, std::string& space,
                        std::string& error) const;

    /// A whole-buffer conversion `from` -> `to` (optimised CPU processor).
    bool conversion(const std::string& from, const std::string& to, ColorConversion& out,
                    std::string& error) const;

private:
    OCIO::ConstConfigRcPtr config_;
    std::string path_;
};

/// Converts interleaved RGB in colour space `space` to L*a*b* (in place) and
/// back, through `xyz_space`. Each call builds its processor once.
bool rgb_to_lab(const ColorContext& ctx, const std::string& space,
                const std::string& xyz_space, float* pixels, long width, long height,
                std::string& error);
bool lab_to_rgb(const ColorContext& ctx, const std::string& space,
                const std::string& xyz_space, float* pixels, long width, long height,
                std::string& error);

} // namespace gk
