#include "denoise/plugin_host.h"

#include <dlfcn.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include "common/spelling.h"
#include "denoise/pixel_repair.h"

namespace gk {

namespace {

constexpr const char* kModuleSuffix = ".so";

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
#if defined(__x86_64__) && defined(__GNUC__)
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

std::vector<std::string> parameter_names(const gkd_filter_plugin& d)
{
    std::vector<std::string> names;
    for (int i = 0; i < d.num_params; ++i)
        names.push_back(d.params[i].name);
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
    if (!in_range(p, p.default_value))
        return "parameter '" + name + "' has default " + format_number(p.default_value) +
               " outside its range " + range_text(p);
    if (p.type == GKD_PARAM_INT && p.default_value != std::floor(p.default_value))
        return "int parameter '" + name + "' has a fractional default " +
               format_number(p.default_value);
    return "";
}

/// Checks what the host relies on before it calls the plugin; "" when sound.
std::string check_descriptor(const gkd_filter_plugin& d, const std::string& file_name)
{
    if (d.api_version != GKD_FILTER_API_VERSION)
        return "was built for filter API version " + std::to_string(d.api_version) +
               ", but this gkdenoise uses version " +
               std::to_string(GKD_FILTER_API_VERSION) +
               "; rebuild the plugin against this gkdenoise's "
               "<gkdenoise/filter_plugin.h>";
    if (!d.name || !d.run || !d.summary || !d.help)
        return "has a descriptor without a name, summary, help or run function";
    if (d.name != file_name)
        return "declares the name '" + std::string(d.name) + "' but its file is named '" +
               file_name + "'; rename one of them";
    if (d.num_params < 0 || (d.num_params > 0 && !d.params))
        return "has a broken parameter table";
    std::set<std::string> seen;
    for (int i = 0; i < d.num_params; ++i) {
        std::string problem = check_param_desc(d.params[i]);
        if (problem.empty() && !seen.insert(d.params[i].name).second)
            problem =
                "parameter '" + std::string(d.params[i].name) + "' is declared twice";
        if (!problem.empty()) return problem;
    }
    return "";
}

} // namespace

FilterPlugin::~FilterPlugin()
{
    if (handle_) dlclose(handle_);
}

bool FilterPlugin::resolve_params(const ParamStrings& given, std::vector<double>& values,
                                  std::string& error) const
{
    const gkd_filter_plugin& d              = *desc_;
    const std::vector<std::string> declared = parameter_names(d);
    for (const auto& [name, text] : given)
        if (std::find(declared.begin(), declared.end(), name) == declared.end()) {
            error = "filter '" + name_ + "' has no parameter '" + name + "'" +
                    did_you_mean(name, declared) +
                    " (parameters: " + join(declared, ", ") + ")";
            return false;
        }
    values.assign(d.num_params, 0.0);
    for (int i = 0; i < d.num_params; ++i) {
        const gkd_param_desc& p = d.params[i];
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

bool FilterPlugin::run(int width, int height, const float* lab, const float* gradient,
                       float* out, const std::vector<double>& params, int nthreads,
                       std::string& error) const
{
    const gkd_filter_plugin& d = *desc_;
    if (int(params.size()) != d.num_params) {
        error = "filter '" + name_ + "' takes " + std::to_string(d.num_params) +
                " parameters, got " + std::to_string(params.size()) +
                "; pass them through resolve_params";
        return false;
    }
    if (width <= 0 || height <= 0) {
        error = "filter '" + name_ + "': empty image";
        return false;
    }
    if (d.needs_gradient && !gradient) {
        error = "filter '" + name_ + "' needs a gradient layer";
        return false;
    }
    // The plugins are promised finite Lab values and unit-or-zero gradients.
    const size_t n = size_t(width) * height * 3;
    std::vector<float> repaired_lab(lab, lab + n);
    repair_nonfinite(repaired_lab.data(), width, height);
    std::vector<float> unit_gradient;
    if (d.needs_gradient) {
        unit_gradient.assign(gradient, gradient + n);
        normalise_directions(unit_gradient.data(), size_t(width) * height);
    }

    char message[1024] = "";
    gkd_filter_job job{};
    job.width      = width;
    job.height     = height;
    job.lab        = repaired_lab.data();
    job.gradient   = d.needs_gradient ? unit_gradient.data() : nullptr;
    job.out        = out;
    job.params     = params.data();
    job.nthreads   = nthreads;
    job.error      = message;
    job.error_size = sizeof(message);
    if (d.run(&job) != 0) {
        error = message[0] ? std::string(message)
                           : "filter '" + name_ + "' failed without saying why";
        return false;
    }
    return true;
}

std::string FilterPlugin::help_text() const
{
    const gkd_filter_plugin& d = *desc_;
    std::vector<std::vector<std::string>> rows{
        {"name", "type", "default", "range", "description"}};
    for (int i = 0; i < d.num_params; ++i) {
        const gkd_param_desc& p = d.params[i];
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
    const std::string program = OIIO::Sysutil::this_program_path();
    if (!program.empty()) {
        const std::string bin_dir = OIIO::Filesystem::parent_path(program);
        path.push_back(bin_dir + "/../" GK_PLUGIN_SUBDIR);
    }
    return path;
}

PluginRegistry::PluginRegistry(std::vector<std::string> search_path)
    : search_path_(std::move(search_path))
{
    bool usable[kNumVariants];
    for (size_t v = 0; v < kNumVariants; ++v)
        usable[v] = variant_usable(kIsaVariants[v]);
    for (const std::string& dir : search_path_) {
        std::map<std::string, ModuleFiles> found;
        scan_directory(dir, found);
        for (const auto& [name, files] : found) {
            std::string chosen = files.baseline;
            for (size_t v = kNumVariants; v-- > 0;)
                if (usable[v] && !files.variants[v].empty()) chosen = files.variants[v];
            if (!chosen.empty())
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
    std::string problem           = !entry ? "does not export " GKD_FILTER_ENTRY_NAME "()"
                                    : !desc ? "returned no descriptor"
                                            : check_descriptor(*desc, name);
    if (!problem.empty()) {
        dlclose(handle);
        error = "filter plugin '" + path + "' " + problem;
        return nullptr;
    }
    std::unique_ptr<FilterPlugin> plugin(new FilterPlugin);
    plugin->handle_ = handle;
    plugin->desc_   = desc;
    plugin->name_   = name;
    plugin->path_   = path;
    return (loaded_[name] = std::move(plugin)).get();
}

} // namespace gk
