// Discovers, loads and validates filter plugins, and runs them with checked
// parameters. This is the only code that touches dlopen.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gkdenoise/filter_plugin.h>

namespace gk {

/// Parameter values by name, as given on the command line ("sigma_d" -> "2").
using ParamStrings = std::map<std::string, std::string>;

/// A loaded, validated plugin. Owns the dlopen handle.
class FilterPlugin {
public:
    ~FilterPlugin();
    const gkd_filter_plugin& descriptor() const { return *desc_; }
    const std::string& name() const { return name_; }
    const std::string& path() const { return path_; }

    /// Resolves user values against the declared table: every name must be
    /// declared (else error naming the closest declared one), every value must
    /// parse as the declared type and lie in range. Missing ones take their
    /// defaults. Returns false and fills `error` otherwise.
    bool resolve_params(const ParamStrings& given, std::vector<double>& values,
                        std::string& error) const;

    /// Runs the filter. `gradient` may be null unless needs_gradient.
    bool run(int width, int height, const float* lab, const float* gradient, float* out,
             const std::vector<double>& params, int nthreads, std::string& error) const;

    /// The --help-filter text: summary, help and the parameter table.
    std::string help_text() const;

private:
    friend class PluginRegistry;
    FilterPlugin()                 = default;
    void* handle_                  = nullptr;
    const gkd_filter_plugin* desc_ = nullptr;
    std::string name_, path_;
};

/// All plugins found on the search path, loaded lazily by name.
class PluginRegistry {
public:
    /// Search path: $GKDENOISE_PLUGIN_PATH (colon-separated, searched first),
    /// then <dir of executable>/../lib/gkdenoise/plugins. Never the current
    /// directory.
    static std::vector<std::string> default_search_path();

    explicit PluginRegistry(std::vector<std::string> search_path = default_search_path());

    /// Names of every plugin found (without loading them all eagerly is not
    /// required; listing may load each to read its summary).
    std::vector<std::string> names() const;

    /// Loads and validates plugin `name`; null with `error` set (naming the
    /// closest known name and the search path) on failure.
    const FilterPlugin* find(const std::string& name, std::string& error) const;

    const std::vector<std::string>& search_path() const { return search_path_; }

private:
    std::vector<std::string> search_path_;
    std::map<std::string, std::string> files_; // name -> chosen module file
    mutable std::map<std::string, std::unique_ptr<FilterPlugin>> loaded_;
};

} // namespace gk
