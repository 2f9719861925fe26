// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Discovers, loads and validates filter plugins, and runs them with checked
// parameters. This is the only code that touches dlopen.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gkdenoise/filter_plugin.h>

#include "common/memory_reuse.h"
#include "common/parallel_chunks.h"

namespace gk {

/// Parameter values by name, as given on the command line ("sigma_d" -> "2").
using ParamStrings = std::map<std::string, std::string>;

/// Layer images handed to a plugin, by the names of filter_plugin.h. Inputs
/// are interleaved floats the host owns; outputs are written by the plugin.
/// Columns [x_begin, x_end) of rows [y_begin, y_end).
struct PixelBox {
    int x_begin = 0, y_begin = 0, x_end = 0, y_end = 0;
    bool empty() const { return x_end <= x_begin || y_end <= y_begin; }
};

struct LayerImages {
    std::map<std::string, const float*> inputs;
    std::map<std::string, float*> outputs;
    /// The pixels whose output the caller uses, clipped to the image: a
    /// plugin may leave the rest of its outputs as given.
    PixelBox region{0, 0, std::numeric_limits<int>::max(),
                    std::numeric_limits<int>::max()};
    /// Within `region`, the pixels whose output is used, if not all: a bit
    /// per pixel of the image, set where used, as gkd_filter_job's
    /// region_pixels lays them out (used_pixel_bits). Null: every pixel of
    /// the region.
    const unsigned char* used = nullptr;
    /// Inputs the caller has already made what filter_plugin.h promises
    /// (finite; the gradient unit or zero), which run() passes without
    /// checking again: the check is a pass over the layer, and a gradient
    /// that fails it (a render's, averaged over the pixel) is copied whole.
    std::set<std::string> conforming;
};

/// A bit per pixel, in pages of its own (memory_reuse.h).
using PixelBits = std::vector<unsigned char, PageAllocator<unsigned char>>;

/// LayerImages' `used` for a width x height image: bit x % 8 of byte
/// y * ((width + 7) / 8) + x / 8 is `used(x, y)`. Rows in parallel.
template <class Used>
PixelBits used_pixel_bits(int width, int height, const Used& used)
{
    const size_t row_bytes = (size_t(width) + 7) / 8;
    PixelBits bits(row_bytes * size_t(height), 0);
    parallel_each(0, height, [&](int64_t y) {
        unsigned char* row = bits.data() + size_t(y) * row_bytes;
        for (int x = 0; x < width; ++x)
            if (used(x, int(y))) row[x / 8] |= (1u << (x % 8));
    });
    return bits;
}

/// Called with the fraction done; returning true asks the plugin to stop.
using CancelCheck = std::function<bool(double fraction)>;

/// A loaded, validated plugin. Owns the dlopen handle.
class FilterPlugin {
public:
    ~FilterPlugin();
    const gkd_filter_plugin& descriptor() const { return *desc_; }
    const std::string& name() const { return name_; }
    const std::string& path() const { return path_; }
    /// The descriptor's tables, copied out of the plugin's struct_size-strided
    /// arrays into this host's layout.
    const std::vector<gkd_param_desc>& params() const { return params_; }
    const std::vector<gkd_layer_desc>& inputs() const { return inputs_; }
    const std::vector<gkd_layer_desc>& outputs() const { return outputs_; }
    bool reads(const std::string& layer) const;
    bool writes(const std::string& layer) const;
    /// The paper's rule: the filter covers mask > 0, the bilateral the rest.
    bool medium_only() const { return desc_->flags & GKD_FILTER_MEDIUM_ONLY; }

    /// Resolves user values against the declared table: every name must be
    /// declared (else error naming the closest declared one), every value must
    /// parse as the declared type and lie in range. Missing ones take their
    /// defaults. Returns false and fills `error` otherwise.
    bool resolve_params(const ParamStrings& given, std::vector<double>& values,
                        std::string& error) const;

    /// Runs the filter on `layers`: every required input must be there, and
    /// every output. Inputs are repaired first as filter_plugin.h promises
    /// (finite values, unit-or-zero gradients).
    bool run(int width, int height, const LayerImages& layers,
             const std::vector<double>& params, int nthreads, std::string& error,
             const CancelCheck& cancel = {}) const;

    /// The paper's filters: Lab of the indirect light in, filtered Lab out.
    /// `gradient` may be null unless the filter reads it.
    bool run(int width, int height, const float* lab, const float* gradient, float* out,
             const std::vector<double>& params, int nthreads, std::string& error) const;

    /// The --help-filter text: summary, help and the parameter table.
    std::string help_text() const;

private:
    friend class PluginRegistry;
    FilterPlugin()                 = default;
    void* handle_                  = nullptr;
    const gkd_filter_plugin* desc_ = nullptr;
    std::vector<gkd_param_desc> params_;
    std::vector<gkd_layer_desc> inputs_, outputs_;
    std::string name_, path_;
};

/// "" when $GKDENOISE_ISA is unset or names an ISA level (x86-64, x86-64-v2,
/// x86-64-v3, x86-64-v4); otherwise what is wrong with it, so that a typo
/// or "native" is refused rather than silently loading the baseline build.
std::string isa_cap_problem();

/// All plugins found on the search path, loaded lazily by name.
class PluginRegistry {
public:
    /// Search path: $GKDENOISE_PLUGIN_PATH (colon-separated, searched first),
    /// then the built-in folder. Never the current directory.
    static std::vector<std::string> default_search_path();
    /// <dir of executable>/../lib/gkdenoise/plugins: the plugins we ship.
    static std::string builtin_folder();

    /// A plugin in another folder with a built-in's name is ignored (with a
    /// warning) unless $GKDENOISE_PLUGIN_OVERRIDE=1, and a folder writable by
    /// others than its owner is not searched: both would let someone else's
    /// code run in place of ours.
    explicit PluginRegistry(std::vector<std::string> search_path = default_search_path(),
                            const std::string& builtin           = builtin_folder());

    /// What was skipped while searching, for the program to print.
    const std::vector<std::string>& warnings() const { return warnings_; }

    /// Names of every plugin found (without loading them all eagerly is not
    /// required; listing may load each to read its summary).
    std::vector<std::string> names() const;

    /// Loads and validates plugin `name`; null with `error` set (naming the
    /// closest known name and the search path) on failure.
    const FilterPlugin* find(const std::string& name, std::string& error) const;

    const std::vector<std::string>& search_path() const { return search_path_; }

private:
    std::vector<std::string> search_path_, warnings_;
    std::map<std::string, std::string> files_; // name -> chosen module file
    mutable std::map<std::string, std::unique_ptr<FilterPlugin>> loaded_;
};

} // namespace gk
