// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The plugin host: discovery, the ISA variant choice, descriptor checks,
// strict parameters, help text and the input repairs it promises plugins.
#include <algorithm>
#include <cstring>
#include <filesystem>

#include <unistd.h>

#include "denoise/pixel_repair.h"
#include "filter_test_support.h"

using namespace gk;
using namespace gk::test;
using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;

namespace {

const FilterPlugin& load(const std::string& name)
{
    std::string error;
    const FilterPlugin* plugin = built_plugins().find(name, error);
    INFO(error);
    REQUIRE(plugin);
    return *plugin;
}

/// The error resolve_params gives for `given` (fails the test if none).
std::string param_error(const std::string& filter, const ParamStrings& given)
{
    std::vector<double> values;
    std::string error;
    CHECK_FALSE(load(filter).resolve_params(given, values, error));
    return error;
}

/// The error `filter` gives when run on a black width x height image,
/// without a gradient layer (fails the test if it succeeds).
std::string run_error(const std::string& filter, int width, int height)
{
    const LabImage img(width, height);
    std::vector<double> params;
    std::string error;
    const FilterPlugin& plugin = load(filter);
    REQUIRE(plugin.resolve_params({}, params, error));
    std::vector<float> out(img.lab.size());
    CHECK_FALSE(plugin.run(img.width, img.height, img.lab.data(), nullptr, out.data(),
                           params, 1, error));
    return error;
}

/// A registry over $GKDENOISE_PLUGIN_PATH = `value` (restored afterwards).
PluginRegistry registry_with_env_path(const std::string& value)
{
    setenv("GKDENOISE_PLUGIN_PATH", value.c_str(), 1);
    PluginRegistry registry; // default_search_path() reads the variable
    unsetenv("GKDENOISE_PLUGIN_PATH");
    return registry;
}

/// The suffix of the best plugin build this CPU runs.
std::string best_build_suffix()
{
    __builtin_cpu_init();
    if (__builtin_cpu_supports("x86-64-v4")) return "/gradient.x86-64-v4.so";
    if (__builtin_cpu_supports("x86-64-v3")) return "/gradient.x86-64-v3.so";
    return "/gradient.so";
}

} // namespace

TEST_CASE("the registry finds volume and the paper's four filters in the build's folder")
{
    const std::vector<std::string> names = built_plugins().names();
    for (const char* name :
         {"volume", "bilateral", "extbilateral", "trilateral", "gradient"}) {
        INFO(name);
        CHECK(std::count(names.begin(), names.end(), name) == 1);
        CHECK(load(name).params()[0].name == std::string("radius"));
    }
}

TEST_CASE("the host loads the best plugin build the CPU runs")
{
    CHECK_THAT(load("gradient").path(), EndsWith(best_build_suffix()));
}

TEST_CASE("GKDENOISE_ISA caps the plugin build the host loads")
{
    std::string error;
    const FilterPlugin* baseline =
        built_plugins(Variant::ForcedBaseline).find("gradient", error);
    REQUIRE(baseline);
    CHECK_THAT(baseline->path(), EndsWith("/gradient.so"));
    const FilterPlugin* v3 = built_plugins(Variant::CappedV3).find("gradient", error);
    REQUIRE(v3);
    if (best_build_suffix() != "/gradient.so")
        CHECK_THAT(v3->path(), EndsWith("/gradient.x86-64-v3.so"));
}

TEST_CASE("a plugin built out of tree loads through GKDENOISE_PLUGIN_PATH")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    REQUIRE(registry.search_path().size() >= 2);
    CHECK(registry.search_path().front() == GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    const FilterPlugin* tiny = registry.find("tiny", error);
    INFO(error);
    REQUIRE(tiny);
    std::vector<double> params;
    REQUIRE(tiny->resolve_params({{"gain", "2"}}, params, error));
    const std::vector<float> lab = {10, -2, 3, 50, 4, -6};
    std::vector<float> out(lab.size());
    REQUIRE(tiny->run(2, 1, lab.data(), nullptr, out.data(), params, 1, error));
    CHECK(out == std::vector<float>{20, -4, 6, 100, 8, -12});
}

namespace {

/// A fresh folder holding the out-of-tree "tiny" plugin as `file`.
std::string folder_with_plugin(const std::string& folder, const std::string& file)
{
    const std::string dir = std::filesystem::temp_directory_path().string() + "/" +
                            folder + std::to_string(::getpid());
    std::filesystem::create_directories(dir);
    std::filesystem::permissions(dir, std::filesystem::perms::owner_all);
    std::filesystem::copy_file(std::string(GK_TEST_OUT_OF_TREE_PLUGIN_DIR) + "/tiny.so",
                               dir + "/" + file,
                               std::filesystem::copy_options::overwrite_existing);
    return dir;
}

} // namespace

TEST_CASE(
    "a user plugin with a built-in's name is ignored unless overriding is asked for")
{
    const std::string dir = folder_with_plugin("gk_shadow", "bilateral.so");
    {
        const PluginRegistry registry = registry_with_env_path(dir);
        std::string error;
        const FilterPlugin* bilateral = registry.find("bilateral", error);
        REQUIRE(bilateral);
        CHECK_THAT(bilateral->path(), !Contains(dir));
        REQUIRE(registry.warnings().size() == 1);
        CHECK_THAT(registry.warnings()[0], Contains("would replace the built-in") &&
                                               Contains("GKDENOISE_PLUGIN_OVERRIDE=1"));
    }
    setenv("GKDENOISE_PLUGIN_OVERRIDE", "1", 1);
    const PluginRegistry registry = registry_with_env_path(dir);
    unsetenv("GKDENOISE_PLUGIN_OVERRIDE");
    // Now the user's file is the one loaded (and refused: it is "tiny" inside).
    std::string error;
    registry.find("bilateral", error);
    CHECK_THAT(error, Contains(dir + "/bilateral.so"));
    CHECK(registry.warnings().empty());
}

TEST_CASE("a plugin folder writable by others is not searched")
{
    const std::string dir = folder_with_plugin("gk_open", "tiny.so");
    std::filesystem::permissions(dir, std::filesystem::perms::all);
    const PluginRegistry registry = registry_with_env_path(dir);
    std::string error;
    CHECK(registry.find("tiny", error) == nullptr);
    REQUIRE_FALSE(registry.warnings().empty());
    CHECK_THAT(registry.warnings()[0],
               Contains("writable by others") && Contains("chmod go-w"));
    std::filesystem::permissions(dir, std::filesystem::perms::owner_all);
    CHECK(registry_with_env_path(dir).find("tiny", error) != nullptr);
}

TEST_CASE("empty and relative GKDENOISE_PLUGIN_PATH entries are not searched")
{
    const PluginRegistry registry = registry_with_env_path(
        std::string(":relative/plugins::") + GK_TEST_OUT_OF_TREE_PLUGIN_DIR + ":.");
    for (const std::string& dir : registry.search_path()) {
        INFO(dir);
        CHECK(dir.front() == '/');
    }
    CHECK(registry.search_path().front() == GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
}

TEST_CASE("a plugin built for another API version is refused with both versions named")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    CHECK(registry.find("from_the_future", error) == nullptr);
    CHECK_THAT(error, Contains("from_the_future.so"));
    CHECK_THAT(error,
               Contains("API version " + std::to_string(GKD_FILTER_API_VERSION + 1)));
    CHECK_THAT(error, Contains("uses version " + std::to_string(GKD_FILTER_API_VERSION)));
    CHECK_THAT(error, Contains("rebuild the plugin"));
}

TEST_CASE("a plugin built for API version 1 is refused naming versions 1 and 2")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    CHECK(registry.find("version_one", error) == nullptr);
    CHECK_THAT(error, Contains("version_one.so"));
    CHECK_THAT(error, Contains("built for filter API version 1,"));
    CHECK_THAT(error, Contains("uses version 2"));
}

TEST_CASE("a descriptor of no version's layout is refused, not read past its end")
{
    // struct_size 2, and version 1's layout claiming version 2: both smaller
    // than a version 2 descriptor, neither version 1's.
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    for (const char* name : {"size_two", "old_layout_claims_two"}) {
        std::string error;
        CHECK(registry.find(name, error) == nullptr);
        CHECK_THAT(error, Contains(std::string(name) + ".so") &&
                              Contains("descriptor of no known layout") &&
                              Contains("rebuild the plugin"));
    }
}

TEST_CASE("a plugin reached through a symlink or a folder writable by others is refused")
{
    // A 700 folder whose plugin is a symlink into a 777 one.
    const std::string safe = folder_with_plugin("gk_link", "unused.so");
    const std::string open = folder_with_plugin("gk_open_target", "tiny.so");
    std::filesystem::permissions(open, std::filesystem::perms::all);
    std::filesystem::remove(safe + "/tiny.so");
    std::filesystem::create_symlink(open + "/tiny.so", safe + "/tiny.so");
    std::string error;
    {
        const PluginRegistry registry = registry_with_env_path(safe);
        CHECK(registry.find("tiny", error) == nullptr);
        REQUIRE_FALSE(registry.warnings().empty());
        CHECK_THAT(registry.warnings()[0], Contains("'" + open + "'") &&
                                               Contains("writable by others") &&
                                               Contains("is not loaded"));
    }
    // A 700 folder inside a 777 (not sticky) one.
    const std::string inner = open + "/inner";
    std::filesystem::create_directories(inner);
    std::filesystem::permissions(inner, std::filesystem::perms::owner_all);
    std::filesystem::copy_file(std::string(GK_TEST_OUT_OF_TREE_PLUGIN_DIR) + "/tiny.so",
                               inner + "/tiny.so");
    {
        const PluginRegistry registry = registry_with_env_path(inner);
        CHECK(registry.find("tiny", error) == nullptr);
        REQUIRE_FALSE(registry.warnings().empty());
        CHECK_THAT(registry.warnings()[0],
                   Contains("'" + open + "' is writable by others") &&
                       Contains("is not searched"));
    }
    std::filesystem::permissions(open, std::filesystem::perms::owner_all);
    CHECK(registry_with_env_path(inner).find("tiny", error) != nullptr);
    CHECK(registry_with_env_path(safe).find("tiny", error) != nullptr);
}

TEST_CASE("a plugin folder owned by another user is refused, also in a sticky folder")
{
    if (::geteuid() != 0) {
        WARN("skipped: only root can give a folder to another user");
        return;
    }
    // As anyone may make /tmp/plugins: theirs, mode 755, in a sticky folder.
    const std::string dir = folder_with_plugin("gk_theirs", "tiny.so");
    REQUIRE(::chown(dir.c_str(), 65534, 65534) == 0);
    const PluginRegistry registry = registry_with_env_path(dir);
    std::string error;
    CHECK(registry.find("tiny", error) == nullptr);
    REQUIRE_FALSE(registry.warnings().empty());
    CHECK_THAT(registry.warnings()[0], Contains("owned by another user (uid 65534)"));
    REQUIRE(::chown(dir.c_str(), 0, 0) == 0);
    CHECK(registry_with_env_path(dir).find("tiny", error) != nullptr);
}

TEST_CASE("a plugin whose radius range no int holds is refused, naming the range")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    CHECK(registry.find("huge_radius", error) == nullptr);
    CHECK_THAT(error, Contains("huge_radius.so") && Contains("'radius'") &&
                          Contains("1e+300") && Contains("4096"));
}

TEST_CASE("a parameter count past the end of the table is refused, not read as entries")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    CHECK(registry.find("overcounted", error) == nullptr);
    CHECK_THAT(error, Contains("overcounted.so") && Contains("parameter entry 1") &&
                          Contains("larger than the table"));
}

TEST_CASE("a plugin's progress callback can cancel its run")
{
    const PluginRegistry registry =
        registry_with_env_path(GK_TEST_OUT_OF_TREE_PLUGIN_DIR);
    std::string error;
    const FilterPlugin* tiny = registry.find("tiny", error);
    REQUIRE(tiny);
    std::vector<double> params;
    REQUIRE(tiny->resolve_params({}, params, error));
    std::vector<float> lab(64 * 64 * 3, 1.0f), out(lab.size());
    LayerImages layers;
    layers.inputs["indirect_lab"]  = lab.data();
    layers.outputs["indirect_lab"] = out.data();
    int calls                      = 0;
    CHECK_FALSE(tiny->run(64, 64, layers, params, 1, error, [&](double) {
        ++calls;
        return true;
    }));
    CHECK(calls == 1);
    CHECK_THAT(error, Contains("'tiny' was cancelled"));
    CHECK(tiny->run(64, 64, layers, params, 1, error, [](double) { return false; }));
}

TEST_CASE("an unknown filter name is refused with the closest known name")
{
    std::string error;
    CHECK(built_plugins().find("gradiant", error) == nullptr);
    CHECK_THAT(error, Contains("no filter plugin 'gradiant'"));
    CHECK_THAT(error, Contains("did you mean 'gradient'?"));
    CHECK_THAT(error, Contains(GK_TEST_BUILT_PLUGIN_DIR));
}

TEST_CASE("an undeclared parameter is refused with the closest declared spelling")
{
    const std::string error = param_error("gradient", {{"sigma_gg", "3"}});
    CHECK_THAT(error, Contains("no parameter 'sigma_gg'"));
    CHECK_THAT(error, Contains("did you mean 'sigma_g'?"));
    CHECK_THAT(error, Contains("radius, sigma_d, sigma_l, sigma_g"));
}

TEST_CASE("a sigma of zero or below is refused naming the parameter, value and range")
{
    const std::string value = GENERATE("0", "-1", "0.0");
    const std::string error = param_error("bilateral", {{"sigma_d", value}});
    CHECK_THAT(error, Contains("sigma_d=" + value + " is out of range"));
    CHECK_THAT(error, Contains("(0, 64]"));
}

TEST_CASE("parameter values must parse completely as their declared type")
{
    CHECK_THAT(param_error("bilateral", {{"sigma_d", "2x"}}),
               Contains("not a finite number"));
    CHECK_THAT(param_error("bilateral", {{"sigma_d", ""}}),
               Contains("not a finite number"));
    CHECK_THAT(param_error("bilateral", {{"sigma_d", "nan"}}),
               Contains("not a finite number"));
    CHECK_THAT(param_error("bilateral", {{"radius", "3.5"}}), Contains("not an integer"));
    CHECK_THAT(param_error("bilateral", {{"radius", "3.0"}}), Contains("not an integer"));
    CHECK_THAT(param_error("bilateral", {{"radius", "33"}}), Contains("[1, 32]"));
}

TEST_CASE("parameters not given take their declared defaults")
{
    std::vector<double> values;
    std::string error;
    REQUIRE(load("trilateral").resolve_params({{"sigma_i", "35.5"}}, values, error));
    CHECK(values == std::vector<double>{6, 2, 2.236, 20, 35.5, 50});
}

TEST_CASE("the help text lists every parameter with its type, default and range")
{
    const std::string help = load("extbilateral").help_text();
    CHECK_THAT(help, Contains("extbilateral: extended bilateral filter"));
    CHECK_THAT(help, Contains("Border:"));
    for (const char* row : {"radius           int    6        [1, 32]",
                            "sigma_d          float  3        (0, 64]",
                            "sigma_l          float  10       (0, 1000000]",
                            "sigma_pre_scale  float  1        (0, 16]"}) {
        INFO(help);
        CHECK_THAT(help, Contains(row));
    }
}

TEST_CASE("a window larger than the image is refused with the largest radius that fits")
{
    CHECK_THAT(run_error("bilateral", 10, 8),
               Contains("13x13 window, larger than the 10x8 image; use radius=3"));
}

TEST_CASE("a NaN or Inf pixel is repaired and does not spread to its neighbours")
{
    LabImage img     = noisy_image(24, 20, 9);
    const auto clean = run_filter("bilateral", img, {{"radius", "3"}});
    img.at(5, 5)[0]  = std::numeric_limits<float>::quiet_NaN();
    img.at(17, 9)[2] = std::numeric_limits<float>::infinity();
    const auto out   = run_filter("bilateral", img, {{"radius", "3"}});
    CHECK(std::all_of(out.begin(), out.end(), [](float v) { return std::isfinite(v); }));
    // Far from both bad pixels nothing changed at all.
    CHECK(out[3 * (19 * 24 + 0)] == clean[3 * (19 * 24 + 0)]);
}

TEST_CASE("the gradient filter without a gradient layer is refused")
{
    CHECK_THAT(run_error("gradient", 16, 16), Contains("needs a gradient layer"));
}

TEST_CASE("a gradient the caller marks conforming is passed as it is; otherwise the host "
          "normalises a copy first, with the same arithmetic")
{
    const LabImage img = noisy_image(24, 20, 4);
    std::vector<float> long_gradient(img.gradient);
    for (float& g : long_gradient)
        g *= 2.0f; // a render's gradient, averaged over the pixel, is never unit length
    std::vector<float> unit_gradient(long_gradient);
    normalise_directions(unit_gradient.data(), unit_gradient.size() / 3);

    std::string error;
    const FilterPlugin* plugin = built_plugins().find("gradient", error);
    REQUIRE(plugin);
    std::vector<double> params;
    REQUIRE(plugin->resolve_params({}, params, error));
    auto filtered = [&](const std::vector<float>& gradient, bool conforming) {
        std::vector<float> out(img.lab.size(), 0.0f);
        LayerImages layers;
        layers.inputs["indirect_lab"]  = img.lab.data();
        layers.inputs["gradient"]      = gradient.data();
        layers.outputs["indirect_lab"] = out.data();
        if (conforming) layers.conforming.insert("gradient");
        REQUIRE(plugin->run(img.width, img.height, layers, params, 2, error));
        return out;
    };
    const std::vector<float> repaired_by_host = filtered(long_gradient, false);
    const std::vector<float> normalised_first = filtered(unit_gradient, true);
    CHECK(std::memcmp(repaired_by_host.data(), normalised_first.data(),
                      repaired_by_host.size() * sizeof(float)) == 0);
    // Marked conforming, a gradient is not checked: the long one changes wG.
    CHECK(filtered(long_gradient, true) != repaired_by_host);
}
