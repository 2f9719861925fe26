// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The --denoise operation, in OpenImageIO's ImageBufAlgo shape: filter the
// light layers of a render (gkrender's, or a production renderer's through a
// preset) and rebuild the beauty as colour - light + filtered light, which
// for gkrender is the paper's direct + filtered indirect (§3).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>

#include "common/aov_layers.h"
#include "denoise/color.h"
#include "denoise/layer_lookup.h"
#include "denoise/pixel_repair.h"
#include "denoise/plugin_host.h"

namespace gk {

/// Layer names to read; the defaults are gkrender's, from its layer list.
/// "" is the unprefixed beauty layer (R,G,B).
struct DenoiseLayers {
    std::string color    = aov_name(Aov::beauty);
    std::string direct   = aov_name(Aov::direct);
    std::string indirect = aov_name(Aov::indirect);
    std::string mask     = aov_name(Aov::mask);
    std::string gradient = aov_name(Aov::gradient);
    std::string alpha    = "A"; // a channel name; only checked when renamed
    /// Every other layer a filter reads (half buffers, variances, guides), by
    /// the plugin's name for it; unset ones are gkrender's names.
    std::map<std::string, std::string> others;
    /// The roles named on the command line ("indirect", "mask"...): a preset
    /// leaves them as given.
    std::set<std::string> given;

    /// The file's layer for plugin layer `name` (filter_plugin.h's list).
    std::string file_layer(const std::string& name) const;
};

/// Where a run's time went (--runstats), in seconds: reading the layers out of
/// the frame (and averaging a window), the Lab conversion, the filtering
/// (each plugin's own run listed within it) and the assembly of the result.
struct DenoiseTimes {
    double layers = 0, lab = 0, filters = 0, assembly = 0;
    std::vector<std::pair<std::string, double>> plugin_runs; // name, seconds
};

struct DenoiseParams {
    const PluginRegistry* plugins = nullptr; // required
    const ColorContext* color     = nullptr; // required
    /// "" is the default: kDefaultFilter, or kFallbackFilter (with a warning)
    /// for an input that lacks the default's layers and no parameters given.
    std::string filter;
    ParamStrings filter_params; // validated by the plugin host
    DenoiseLayers layers;
    /// A renderer's layer names (renderer_presets.h): "" detects the renderer
    /// from the file's header, else gkrender's names are used.
    std::string preset;
    std::string colorspace; // "" = the file's oiio:ColorSpace, else scene_linear
    std::string xyz;        // used only if the config lacks cie_xyz_d65_interchange
    std::function<void(const std::string&)> warn; // warnings (e.g. NaN repair)
    std::function<void(const std::string&)> note; // what was chosen (verbose)
    bool progress = false;                        // progress bar on a terminal
    /// --denoise:frames=K: neighbouring frames of the shot, nearest first
    /// (temporal_window.h). Empty: the spatial filter alone, exactly.
    std::vector<std::shared_ptr<const OIIO::ImageBuf>> earlier, later;
    DenoiseTimes* times = nullptr; // filled in where given
};

/// --denoise's default filter, and the one it falls back to for inputs
/// without half buffers and guides (renders not from gkrender).
constexpr const char* kDefaultFilter  = "volume";
constexpr const char* kFallbackFilter = "gradient";
/// The filter that needs no guide at all: for renders without a density
/// gradient or medium mask, and the paper's choice outside the medium.
constexpr const char* kPlainFilter = "bilateral";

/// The suffix of the output layer that holds the filtered indirect light.
constexpr const char* kDenoisedSuffix = "_denoised";

/// Writes into `dst` a copy of `src` whose colour layer has each light layer
/// the chosen filter filters replaced by its filtered version (colour -
/// light + filtered light), plus a layer "<layer>_denoised" for each
/// filtered one. A deep input is denoised flattened and comes back deep, its
/// samples rescaled to flatten to the result (deep_redistribute.h; no
/// "_denoised" layers then). A filter that covers only the medium (the paper's
/// four) filters the indirect light where mask is 1, the plain bilateral
/// where it is 0, and fractional masks get a linear blend of the two. Every
/// other channel, the windows and the metadata are kept; gkdenoise:filter and
/// gkdenoise:params are added. Returns false with dst's error set on failure.
bool denoise(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const DenoiseParams& params,
             OIIO::ROI roi = {}, int nthreads = 0);

/// With dst and src the same flat image that already has every channel the
/// run adds (denoised_channels), the run writes into it in place: no copy
/// of the frame.
///
/// The channels denoise() would append to an image of `spec` with `params`
/// ("<layer>_denoised.R", ...), in the order it appends them: empty when it
/// appends none, or when the run would fail (it reports that itself). A
/// reader that allocates them with the image lets the run work in place.
std::vector<std::string> denoised_channels(const OIIO::ImageSpec& spec,
                                           const DenoiseParams& params);

/// Convenience wrapper; check the result's has_error().
OIIO::ImageBuf denoise(const OIIO::ImageBuf& src, const DenoiseParams& params,
                       OIIO::ROI roi = {}, int nthreads = 0);

} // namespace gk
