// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/plugin_host.h"

#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include "common/crash_report.h"
#include "common/echo.h"
#include "common/spelling.h"
#include "denoise/pixel_repair.h"

namespace gk {

namespace {

constexpr const char* kModuleSuffix = ".so";

/// The largest radius a plugin may declare: a window of 2 * 4096 + 1 pixels
/// is beyond any image this tool filters in one piece.
constexpr double kMaxRadius = 4096;

/// Builds of each plugin above the baseline, best first: NAME<suffix>.so.
/// plugins/CMakeLists.txt makes them; the suffix is the -march they use.
struct IsaVariant {
    const char* suffix;
    const char* cpu_level; // as __builtin_cpu_supports names it (GCC >= 12)
};
constexpr IsaVariant kIsaVariants[] = {{".x86-64-v4", "x86-64-v4"},
                                       {".x86-64-v3", "x86-64-v3"}};
constexpr size_t kNumVariants       = sizeof(kIsaVariants) / sizeof(kIsaVariants[0]);

/// Whether this CPU (and OS: libgcc checks the saved register state) runs
/// variant `v`, and $GKDENOISE_ISA (x86-64, x86-64-v3, ...) does not cap it
/// lower: the cap measures or rules out a build.
bool variant_usable(const IsaVariant& v)
{
    const char* cap = std::getenv("GKDENOISE_ISA");
    // The level names sort in their order: "x86-64" < "x86-64-v3" < "x86-64-v4".
    if (cap && *cap && std::string(cap) < v.cpu_level) return false;
#if defined(__x86_64__) && defined(__clang__)
    // Clang 14 knows the features, not the level names: the levels' defining
    // features (x86-64-v3: AVX2, FMA, BMI1/2...; v4 adds AVX-512 F/BW/CD/DQ/VL).
    __builtin_cpu_init();
    const bool v3 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                    __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
    if (std::string(v.cpu_level) == "x86-64-v4")
        return v3 && __builtin_cpu_supports("avx512f") &&
               __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512cd") &&
               __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
    return v3;
#elif defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();
    if (std::string(v.cpu_level) == "x86-64-v4")
        return __builtin_cpu_supports("x86-64-v4");
    return __builtin_cpu_supports("x86-64-v3");
#else
    return false;
#endif
}

bool ends_with(const std::string& s, const std::string& suffix)
{
    return s.size() > suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string strip_suffix(const std::string& s, const std::string& suffix)
{
    return s.substr(0, s.size() - suffix.size());
}

/// The builds of one plugin found in one directory.
struct ModuleFiles {
    std::string baseline;
    std::string variants[kNumVariants]; // as kIsaVariants
};

/// Collects NAME.so and NAME.<variant>.so files in `dir`.
void scan_directory(const std::string& dir, std::map<std::string, ModuleFiles>& found)
{
    std::vector<std::string> entries;
    if (!OIIO::Filesystem::get_directory_entries(dir, entries)) return;
    for (const std::string& path : entries) {
        const std::string file = OIIO::Filesystem::filename(path);
        if (!ends_with(file, kModuleSuffix) || !OIIO::Filesystem::is_regular(path))
            continue;
        const std::string stem = strip_suffix(file, kModuleSuffix);
        size_t v               = 0;
        while (v < kNumVariants && !ends_with(stem, kIsaVariants[v].suffix))
            ++v;
        if (v < kNumVariants)
            found[strip_suffix(stem, kIsaVariants[v].suffix)].variants[v] = path;
        else
            found[stem].baseline = path;
    }
}

std::string join(const std::vector<std::string>& items, const char* separator)
{
    return OIIO::Strutil::join(items, separator);
}

/// Shortest decimal that reads back as `v` (no trailing zeros).
std::string format_number(double v)
{
    std::ostringstream s;
    s.precision(15);
    s << v;
    return s.str();
}

std::string type_name(gkd_param_type type)
{
    return type == GKD_PARAM_INT ? "int" : "float";
}

/// "(0, 64]" or "[1, 32]".
std::string range_text(const gkd_param_desc& p)
{
    return (p.min_exclusive ? "(" : "[") + format_number(p.min_value) + ", " +
           format_number(p.max_value) + "]";
}

bool in_range(const gkd_param_desc& p, double v)
{
    const bool above_min = p.min_exclusive ? v > p.min_value : v >= p.min_value;
    return above_min && v <= p.max_value;
}

/// The whole of `text` as a finite number; ints must be integers.
bool parse_value(const std::string& text, gkd_param_type type, double& value)
{
    const char* begin = text.data();
    const char* end   = begin + text.size();
    if (type == GKD_PARAM_INT) {
        long long i    = 0;
        auto [ptr, ec] = std::from_chars(begin, end, i);
        value          = double(i);
        return ec == std::errc() && ptr == end && !text.empty();
    }
    auto [ptr, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && ptr == end && !text.empty() && std::isfinite(value);
}

std::vector<std::string> parameter_names(const std::vector<gkd_param_desc>& params)
{
    std::vector<std::string> names;
    for (const gkd_param_desc& p : params)
        names.push_back(p.name);
    return names;
}

/// Checks one declared parameter; "" when it is sound.
std::string check_param_desc(const gkd_param_desc& p)
{
    if (!p.name || !*p.name) return "a parameter has no name";
    const std::string name = p.name;
    if (p.type != GKD_PARAM_FLOAT && p.type != GKD_PARAM_INT)
        return "parameter '" + name + "' has an unknown type " +
               std::to_string(int(p.type));
    if (!(p.min_value <= p.max_value))
        return "parameter '" + name + "' has an empty range " + range_text(p);
    // An int's value is converted to int, and the host sizes windows and
    // margins from the radius.
    const bool radius    = name == "radius";
    const double lowest  = radius ? 0.0 : double(INT_MIN);
    const double highest = radius ? kMaxRadius : double(INT_MAX);
    if (p.type == GKD_PARAM_INT && (p.min_value < lowest || p.max_value > highest))
        return "int parameter '" + name + "' has the range " + range_text(p) +
               ", beyond what the host takes (" + format_number(lowest) + " to " +
               format_number(highest) + ")";
    if (name == "radius" && p.type != GKD_PARAM_INT)
        return "parameter 'radius' must be an int: the host sizes windows from it";
    if (!in_range(p, p.default_value))
        return "parameter '" + name + "' has default " + format_number(p.default_value) +
               " outside its range " + range_text(p);
    if (p.type == GKD_PARAM_INT && p.default_value != std::floor(p.default_value))
        return "int parameter '" + name + "' has a fractional default " +
               format_number(p.default_value);
    return "";
}

/// The layers filter_plugin.h names: channel count, and whether a plugin
/// may write it.
struct KnownLayer {
    const char* name;
    int channels;
    bool output;
};
constexpr KnownLayer kKnownLayers[] = {
    {"indirect_lab", 3, true},
    {"gradient", 3, false},
    {"mask", 1, false},
    {"depth", 1, false},
    {"optical_depth", 1, false},
    {"direct", 3, true},
    {"indirect", 3, true},
    {"direct_a", 3, false},
    {"direct_b", 3, false},
    {"indirect_a", 3, false},
    {"indirect_b", 3, false},
    {"direct_variance", 3, false},
    {"indirect_variance", 3, false},
    {"guide_direct", 3, false},
    {"guide_indirect", 3, false},
    {"guide_transmitted", 3, false},
    {"remainder", 3, true},
    {"remainder_a", 3, false},
    {"remainder_b", 3, false},
    {"remainder_variance", 3, false},
};

const KnownLayer* known_layer(const std::string& name)
{
    for (const KnownLayer& k : kKnownLayers)
        if (name == k.name) return &k;
    return nullptr;
}

/// The elements of a plugin's table, `count` structs of at least `T`'s size
/// apart (a newer plugin's may be larger; see filter_plugin.h), copied into
/// this host's layout. "" when sound, else what is wrong.
template <class T>
std::string copy_table(const T* table, int count, const char* what, std::vector<T>& out)
{
    out.clear();
    if (count < 0 || count > 1024 || (count > 0 && !table))
        return std::string("has a broken ") + what + " table";
    if (count == 0) return "";
    const size_t stride = table->struct_size;
    if (stride > 16 * sizeof(T))
        return std::string("has ") + what + " entries of " + std::to_string(stride) +
               " bytes, more than any version of this API could have; the descriptor is "
               "broken";
    if (stride < sizeof(T))
        return std::string("has ") + what + " entries of " + std::to_string(stride) +
               " bytes, fewer than the " + std::to_string(sizeof(T)) +
               " of this API; rebuild it against this gkdenoise's header";
    for (int i = 0; i < count; ++i) {
        T entry;
        std::memcpy(&entry, reinterpret_cast<const char*>(table) + size_t(i) * stride,
                    sizeof(T));
        // C cannot tell a count past the end of its table; an entry that
        // does not start with the table's entry size is the usual sign.
        if (entry.struct_size != stride)
            return std::string("has ") + what + " entry " + std::to_string(i) +
                   " of size " + std::to_string(entry.struct_size) + " in a table of " +
                   std::to_string(stride) + "-byte entries: is its count (" +
                   std::to_string(count) + ") larger than the table?";
        out.push_back(entry);
    }
    return "";
}

std::string check_layers(const std::vector<gkd_layer_desc>& layers, bool outputs)
{
    std::set<std::string> seen;
    for (const gkd_layer_desc& l : layers) {
        const std::string name  = l.name ? l.name : "";
        const KnownLayer* known = known_layer(name);
        if (!known)
            return "declares an unknown " + std::string(outputs ? "output" : "input") +
                   " layer '" + name + "' (see <gkdenoise/filter_plugin.h>)";
        if (l.channels != known->channels)
            return "declares layer '" + name + "' with " + std::to_string(l.channels) +
                   " channels; it has " + std::to_string(known->channels);
        if (outputs && !known->output) return "cannot write layer '" + name + "'";
        if (!seen.insert(name).second) return "declares layer '" + name + "' twice";
    }
    return "";
}

constexpr int kNoLayout = -1;

/// The API version a descriptor was built for, or kNoLayout where its
/// layout is no version's. Version 1 descriptors began with `int api_version` where
/// version 2 has `size_t struct_size`, which is never below the size of the
/// version 2 struct: a smaller first field is an old descriptor's version,
/// and that can only be 1 (a struct_size of 2, or a version 1 layout that
/// claims version 2, would be read past its end).
int descriptor_version(const gkd_filter_plugin& d)
{
    if (d.struct_size >= offsetof(gkd_filter_plugin, run) + sizeof(d.run))
        return d.api_version;
    int old_version = 0;
    std::memcpy(&old_version, &d, sizeof(int));
    return old_version == 1 ? 1 : kNoLayout;
}

/// Checks the descriptor's own fields, before its tables are copied.
std::string check_header(const gkd_filter_plugin& d, const std::string& file_name)
{
    const int version = descriptor_version(d);
    if (version == kNoLayout)
        return "has a descriptor of no known layout (its struct_size, " +
               std::to_string(d.struct_size) + ", is below the " +
               std::to_string(sizeof(gkd_filter_plugin)) + " bytes of a version " +
               std::to_string(GKD_FILTER_API_VERSION) +
               " descriptor); rebuild the plugin against this gkdenoise's "
               "<gkdenoise/filter_plugin.h>";
    if (version != GKD_FILTER_API_VERSION)
        return "was built for filter API version " + std::to_string(version) +
               ", but this gkdenoise uses version " +
               std::to_string(GKD_FILTER_API_VERSION) +
               "; rebuild the plugin against this gkdenoise's "
               "<gkdenoise/filter_plugin.h>";
    if (!d.name || !d.run || !d.summary || !d.help)
        return "has a descriptor without a name, summary, help or run function";
    if (d.name != file_name)
        return "declares the name '" + std::string(d.name) + "' but its file is named '" +
               file_name + "'; rename one of them";
    return "";
}

/// Checks the copied tables; "" when sound.
std::string check_tables(const std::vector<gkd_param_desc>& params,
                         const std::vector<gkd_layer_desc>& inputs,
                         const std::vector<gkd_layer_desc>& outputs, int flags)
{
    auto writes = [&](const char* name) {
        return std::any_of(outputs.begin(), outputs.end(), [&](const gkd_layer_desc& l) {
            return l.name && std::string(l.name) == name;
        });
    };
    // The host blends a medium-only filter's indirect Lab with the bilateral's.
    if ((flags & GKD_FILTER_MEDIUM_ONLY) &&
        !(outputs.size() == 1 && writes("indirect_lab")))
        return "is flagged GKD_FILTER_MEDIUM_ONLY but does not write indirect_lab alone";
    if (writes("indirect") && writes("indirect_lab"))
        return "writes both indirect and indirect_lab; choose one";
    std::set<std::string> seen;
    for (const gkd_param_desc& p : params) {
        std::string problem = check_param_desc(p);
        if (problem.empty() && !seen.insert(p.name).second)
            problem = "parameter '" + std::string(p.name) + "' is declared twice";
        if (!problem.empty()) return problem;
    }
    if (outputs.empty()) return "declares no output layer";
    std::string problem = check_layers(inputs, false);
    return problem.empty() ? check_layers(outputs, true) : problem;
}

} // namespace

std::string isa_cap_problem()
{
    const char* cap = std::getenv("GKDENOISE_ISA");
    if (!cap || !*cap) return "";
    const std::vector<std::string> levels = {"x86-64", "x86-64-v2", "x86-64-v3",
                                             "x86-64-v4"};
    if (std::find(levels.begin(), levels.end(), cap) != levels.end()) return "";
    return "GKDENOISE_ISA='" + std::string(cap) + "' is not an ISA level" +
           did_you_mean(OIIO::Strutil::lower(cap), levels) + " (" + join(levels, ", ") +
           "; unset it to load the best build this CPU runs)";
}

FilterPlugin::~FilterPlugin()
{
    if (handle_) dlclose(handle_);
}

bool FilterPlugin::resolve_params(const ParamStrings& given, std::vector<double>& values,
                                  std::string& error) const
{
    const std::vector<std::string> declared = parameter_names(params_);
    for (const auto& [name, text] : given)
        if (std::find(declared.begin(), declared.end(), name) == declared.end()) {
            error = "filter '" + name_ + "' has no parameter '" + name + "'" +
                    did_you_mean(name, declared) +
                    " (parameters: " + join(declared, ", ") + ")";
            return false;
        }
    values.assign(params_.size(), 0.0);
    for (size_t i = 0; i < params_.size(); ++i) {
        const gkd_param_desc& p = params_[i];
        const auto it           = given.find(p.name);
        if (it == given.end()) {
            values[i] = p.default_value;
            continue;
        }
        const std::string where = "filter '" + name_ + "': " + p.name + "=" + it->second;
        if (!parse_value(it->second, p.type, values[i])) {
            error = where + " is not " +
                    (p.type == GKD_PARAM_INT ? "an integer" : "a finite number");
            return false;
        }
        if (!in_range(p, values[i])) {
            error =
                where + " is out of range; " + p.name + " must lie in " + range_text(p);
            return false;
        }
    }
    return true;
}

bool FilterPlugin::reads(const std::string& layer) const
{
    return std::any_of(inputs_.begin(), inputs_.end(),
                       [&](const gkd_layer_desc& l) { return layer == l.name; });
}

bool FilterPlugin::writes(const std::string& layer) const
{
    return std::any_of(outputs_.begin(), outputs_.end(),
                       [&](const gkd_layer_desc& l) { return layer == l.name; });
}

namespace {

/// A copy of input `layer` made as filter_plugin.h promises: finite values
/// (each bad pixel replaced by its finite neighbours' mean) and, for the
/// gradient, unit-or-zero vectors.
std::vector<float> repaired_input(const gkd_layer_desc& layer, const float* pixels,
                                  int width, int height)
{
    const size_t n = size_t(width) * height;
    std::vector<float> copy(pixels, pixels + n * size_t(layer.channels));
    if (layer.channels == 3)
        repair_nonfinite(copy.data(), width, height);
    else
        for (float& v : copy)
            if (!std::isfinite(v)) v = 0;
    if (std::string(layer.name) == "gradient") normalise_directions(copy.data(), n);
    return copy;
}

/// Whether repaired_input would change `pixels`: a non-finite value, or a
/// gradient that normalising changes (the same arithmetic, so a unit vector
/// that rounding would move counts as changed).
bool needs_repair(const gkd_layer_desc& layer, const float* pixels, size_t n)
{
    if (!all_finite(pixels, n * size_t(layer.channels))) return true;
    return std::string(layer.name) == "gradient" && !directions_normalised(pixels, n);
}

/// The C progress callback's context: the host's CancelCheck.
int call_cancel_check(void* context, double fraction)
{
    const CancelCheck& cancel = *static_cast<const CancelCheck*>(context);
    return cancel(fraction) ? 1 : 0;
}

} // namespace

bool FilterPlugin::run(int width, int height, const LayerImages& layers,
                       const std::vector<double>& params, int nthreads,
                       std::string& error, const CancelCheck& cancel) const
{
    if (params.size() != params_.size()) {
        error = "filter '" + name_ + "' takes " + std::to_string(params_.size()) +
                " parameters, got " + std::to_string(params.size()) +
                "; pass them through resolve_params";
        return false;
    }
    if (width <= 0 || height <= 0) {
        error = "filter '" + name_ + "': empty image";
        return false;
    }
    std::vector<std::vector<float>> repaired;
    std::vector<gkd_layer> inputs, outputs;
    for (const gkd_layer_desc& l : inputs_) {
        auto it             = layers.inputs.find(l.name);
        const float* pixels = it == layers.inputs.end() ? nullptr : it->second;
        if (!pixels && !(l.flags & GKD_LAYER_OPTIONAL)) {
            error = "filter '" + name_ + "' needs a " + l.name + " layer";
            return false;
        }
        // Passed as they are where the promise already holds (inputs are
        // read-only to plugins): a copy per layer costs a frame's worth of
        // memory for the volume filter's dozen inputs.
        float* input = const_cast<float*>(pixels);
        if (pixels && !layers.conforming.count(l.name) &&
            needs_repair(l, pixels, size_t(width) * height)) {
            repaired.push_back(repaired_input(l, pixels, width, height));
            input = repaired.back().data();
        }
        inputs.push_back({sizeof(gkd_layer), l.name, l.channels, input});
    }
    for (const gkd_layer_desc& l : outputs_) {
        auto it       = layers.outputs.find(l.name);
        float* pixels = it == layers.outputs.end() ? nullptr : it->second;
        if (!pixels && !(l.flags & GKD_LAYER_OPTIONAL)) {
            error = "filter '" + name_ + "' writes a " + l.name +
                    " layer, but none was given";
            return false;
        }
        outputs.push_back({sizeof(gkd_layer), l.name, l.channels, pixels});
    }

    // One byte more than the plugin is told, always NUL: a plugin that fills
    // the buffer without terminating it cannot make the host read past it.
    char message[1025] = "";
    gkd_filter_job job{};
    job.struct_size      = sizeof(job);
    job.width            = width;
    job.height           = height;
    job.inputs           = inputs.data();
    job.num_inputs       = int(inputs.size());
    job.outputs          = outputs.data();
    job.num_outputs      = int(outputs.size());
    job.params           = params.data();
    job.nthreads         = nthreads;
    job.progress         = cancel ? call_cancel_check : nullptr;
    job.progress_context = cancel ? const_cast<CancelCheck*>(&cancel) : nullptr;
    job.error            = message;
    job.error_size       = sizeof(message) - 1;
    job.region_x_begin   = std::clamp(layers.region.x_begin, 0, width - 1);
    job.region_y_begin   = std::clamp(layers.region.y_begin, 0, height - 1);
    job.region_x_end     = std::clamp(layers.region.x_end, job.region_x_begin + 1, width);
    job.region_y_end  = std::clamp(layers.region.y_end, job.region_y_begin + 1, height);
    job.region_pixels = layers.used;
    int status        = GKD_RUN_FAILED;
    try {
        CrashAttribution culprit("filter plugin '" + name_ + "' (" + path_ + "), in run");
        status = desc_->run(&job);
    } catch (const std::exception& e) {
        error = "filter '" + name_ + "' (" + path_ +
                ") let an exception out of run: " + echoed(e.what()) +
                " (a plugin must catch it and return GKD_RUN_FAILED)";
        return false;
    } catch (...) {
        error = "filter '" + name_ + "' (" + path_ +
                ") let an exception of unknown type out of run (a plugin must catch it "
                "and return GKD_RUN_FAILED)";
        return false;
    }
    if (status == GKD_RUN_OK) return true;
    if (status == GKD_RUN_CANCELLED)
        error = "filter '" + name_ + "' was cancelled";
    else
        error = message[0] ? std::string(message)
                           : "filter '" + name_ + "' failed without saying why";
    return false;
}

bool FilterPlugin::run(int width, int height, const float* lab, const float* gradient,
                       float* out, const std::vector<double>& params, int nthreads,
                       std::string& error) const
{
    LayerImages layers;
    layers.inputs["indirect_lab"] = lab;
    if (gradient) layers.inputs["gradient"] = gradient;
    layers.outputs["indirect_lab"] = out;
    return run(width, height, layers, params, nthreads, error);
}

std::string FilterPlugin::help_text() const
{
    const gkd_filter_plugin& d = *desc_;
    std::vector<std::vector<std::string>> rows{
        {"name", "type", "default", "range", "description"}};
    for (const gkd_param_desc& p : params_) {
        rows.push_back({p.name, type_name(p.type), format_number(p.default_value),
                        range_text(p), p.help ? p.help : ""});
    }
    std::vector<size_t> widths(rows[0].size(), 0);
    for (const auto& row : rows)
        for (size_t c = 0; c < row.size(); ++c)
            widths[c] = std::max(widths[c], row[c].size());

    std::ostringstream text;
    text << d.name << ": " << d.summary << "\n\n"
         << d.help << "\n\nParameters ("
         << "--denoise:filter=" << d.name << ":NAME=VALUE):\n";
    for (const auto& row : rows) {
        text << " ";
        for (size_t c = 0; c + 1 < row.size(); ++c)
            text << " " << row[c] << std::string(widths[c] - row[c].size() + 1, ' ');
        text << " " << row.back() << "\n";
    }
    auto names = [](const std::vector<gkd_layer_desc>& layers) {
        std::vector<std::string> out;
        for (const gkd_layer_desc& l : layers)
            out.push_back(std::string(l.name) +
                          ((l.flags & GKD_LAYER_OPTIONAL) ? " (optional)" : ""));
        return join(out, ", ");
    };
    text << "\nReads: " << names(inputs_) << "\nWrites: " << names(outputs_) << "\n";
    if (medium_only())
        text << "Covers the pixels that show the medium; the bilateral filters the rest "
                "and the two are blended by the mask.\n";
    text << "\nModule: " << path_ << "\n";
    return text.str();
}

std::vector<std::string> PluginRegistry::default_search_path()
{
    std::vector<std::string> path;
    // Empty and relative entries are skipped: they would make what gets
    // loaded depend on the current directory.
    if (const char* env = std::getenv("GKDENOISE_PLUGIN_PATH"))
        for (const std::string& dir : OIIO::Strutil::splits(env, ":"))
            if (!dir.empty() && OIIO::Filesystem::path_is_absolute(dir))
                path.push_back(dir);
    if (const std::string builtin = builtin_folder(); !builtin.empty())
        path.push_back(builtin);
    return path;
}

std::string PluginRegistry::builtin_folder()
{
    const std::string program = OIIO::Sysutil::this_program_path();
    if (program.empty()) return "";
    return OIIO::Filesystem::parent_path(program) + "/../" GK_PLUGIN_SUBDIR;
}

namespace {

bool same_folder(const std::string& a, const std::string& b)
{
    std::error_code error;
    return std::filesystem::equivalent(a, b, error);
}

/// Why `path` may have been put there by someone else ("" if not): it, or a
/// folder above it, is owned by another user than us or root, or writable by
/// others than its owner (OpenSSH's rule for its keys). Checked on the real
/// path, so that a symlink cannot lead out of the checked folders. A sticky
/// folder (/tmp) may be writable by all: others can create entries in it
/// but not replace ours, and what they create is theirs, which fails.
std::string why_untrusted(const std::string& path)
{
    std::error_code error;
    std::filesystem::path real = std::filesystem::canonical(path, error);
    if (error) return "";
    const std::string leads_to =
        real != std::filesystem::path(path)
            ? OIIO::Strutil::fmt::format(" (where '{}' leads)", path)
            : "";
    for (std::filesystem::path at = real;; at = at.parent_path()) {
        struct stat st {};
        if (::stat(at.c_str(), &st) != 0) return "";
        const std::string shown = "'" + at.string() + "'" + (at == real ? leads_to : "");
        if (st.st_uid != ::geteuid() && st.st_uid != 0)
            return OIIO::Strutil::fmt::format("{} is owned by another user (uid {})",
                                              shown, st.st_uid);
        const bool open_to_others = st.st_mode & (S_IWGRP | S_IWOTH);
        const bool sticky_folder  = S_ISDIR(st.st_mode) && (st.st_mode & S_ISVTX);
        if (open_to_others && !sticky_folder)
            return OIIO::Strutil::fmt::format(
                "{} is writable by others than its owner (mode {:o})", shown,
                st.st_mode & 0777);
        if (at == at.parent_path()) return "";
    }
}

/// Why `dir` must not be searched ("" if it may be).
std::string unsafe_folder(const std::string& dir)
{
    const std::string why = why_untrusted(dir);
    if (why.empty()) return "";
    return OIIO::Strutil::fmt::format(
        "plugin folder '{}' is not searched: {}, and whoever can write there could "
        "run code in gkdenoise; chmod go-w it, or chown it to yourself",
        dir, why);
}

/// Why module file `path` must not be loaded ("" if it may be).
std::string unsafe_module(const std::string& path)
{
    const std::string why = why_untrusted(path);
    if (why.empty()) return "";
    return OIIO::Strutil::fmt::format(
        "plugin '{}' is not loaded: {}; chmod go-w it, or chown it to yourself", path,
        why);
}

} // namespace

PluginRegistry::PluginRegistry(std::vector<std::string> search_path,
                               const std::string& builtin)
    : search_path_(std::move(search_path))
{
    bool usable[kNumVariants];
    for (size_t v = 0; v < kNumVariants; ++v)
        usable[v] = variant_usable(kIsaVariants[v]);
    const char* override_env = std::getenv("GKDENOISE_PLUGIN_OVERRIDE");
    const bool may_override  = override_env && std::string(override_env) == "1";
    // The built-in names first, so a user folder earlier on the path cannot
    // silently take them.
    std::map<std::string, ModuleFiles> builtins;
    if (!builtin.empty() && unsafe_folder(builtin).empty())
        scan_directory(builtin, builtins);
    for (const std::string& dir : search_path_) {
        if (const std::string why = unsafe_folder(dir); !why.empty()) {
            warnings_.push_back(why);
            continue;
        }
        const bool is_builtin = !builtin.empty() && same_folder(dir, builtin);
        std::map<std::string, ModuleFiles> found;
        scan_directory(dir, found);
        for (const auto& [name, files] : found) {
            std::string chosen = files.baseline;
            for (size_t v = kNumVariants; v-- > 0;)
                if (usable[v] && !files.variants[v].empty()) chosen = files.variants[v];
            if (chosen.empty()) continue;
            if (const std::string why = unsafe_module(chosen); !why.empty()) {
                warnings_.push_back(why);
                continue;
            }
            if (!is_builtin && builtins.count(name) && !may_override) {
                warnings_.push_back(OIIO::Strutil::fmt::format(
                    "plugin '{}' would replace the built-in filter of that name: "
                    "ignored (set GKDENOISE_PLUGIN_OVERRIDE=1 to use it, or rename it)",
                    chosen));
                continue;
            }
            files_.emplace(name, chosen); // an earlier directory wins
        }
    }
}

std::vector<std::string> PluginRegistry::names() const
{
    std::vector<std::string> names;
    for (const auto& entry : files_)
        names.push_back(entry.first);
    return names;
}

const FilterPlugin* PluginRegistry::find(const std::string& name,
                                         std::string& error) const
{
    if (auto it = loaded_.find(name); it != loaded_.end()) return it->second.get();
    const auto file = files_.find(name);
    if (file == files_.end()) {
        const std::vector<std::string> known = names();
        error = "no filter plugin '" + name + "'" + did_you_mean(name, known) +
                " (filters: " + (known.empty() ? "none" : join(known, ", ")) +
                "; searched: " + join(search_path_, ":") + ")";
        return nullptr;
    }
    const std::string& path = file->second;
    // Its static constructors run in dlopen, and its descriptor and tables
    // are its memory: a wrong count can fault while we read them.
    CrashAttribution culprit("filter plugin '" + path +
                             "', loading it or reading its descriptor");
    // RTLD_NOW: an unresolved symbol fails here, not in the middle of a run.
    // RTLD_LOCAL: two builds of the same inline code must not interpose.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* why = dlerror();
        error =
            "cannot load filter plugin '" + path + "': " + (why ? why : "unknown error");
        return nullptr;
    }
    auto entry =
        reinterpret_cast<gkd_filter_entry_fn>(dlsym(handle, GKD_FILTER_ENTRY_NAME));
    const gkd_filter_plugin* desc = entry ? entry() : nullptr;
    std::unique_ptr<FilterPlugin> plugin(new FilterPlugin);
    std::string problem = !entry  ? "does not export " GKD_FILTER_ENTRY_NAME "()"
                          : !desc ? "returned no descriptor"
                                  : check_header(*desc, name);
    if (problem.empty())
        problem =
            copy_table(desc->params, desc->num_params, "parameter", plugin->params_);
    if (problem.empty())
        problem =
            copy_table(desc->inputs, desc->num_inputs, "input layer", plugin->inputs_);
    if (problem.empty())
        problem = copy_table(desc->outputs, desc->num_outputs, "output layer",
                             plugin->outputs_);
    if (problem.empty())
        problem =
            check_tables(plugin->params_, plugin->inputs_, plugin->outputs_, desc->flags);
    if (!problem.empty()) {
        dlclose(handle);
        error = "filter plugin '" + path + "' " + problem;
        return nullptr;
    }
    plugin->handle_ = handle;
    plugin->desc_   = desc;
    plugin->name_   = name;
    plugin->path_   = path;
    return (loaded_[name] = std::move(plugin)).get();
}

} // namespace gk
