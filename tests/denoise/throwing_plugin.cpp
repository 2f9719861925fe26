// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A C++ filter plugin whose run lets an exception out, across the C ABI, as a
// plugin that does not use plugins/common/plugin_job.h's wrapper might: the
// host must name the plugin, not print the bare message.
#include <stdexcept>

#include <gkdenoise/filter_plugin.h>

namespace {

const gkd_layer_desc kLab[] = {{sizeof(gkd_layer_desc), "indirect_lab", 3, 0}};

int run(const gkd_filter_job*)
{
    throw std::runtime_error("boom across the C ABI");
}

const gkd_filter_plugin kPlugin = {
    sizeof(gkd_filter_plugin),
    GKD_FILTER_API_VERSION,
    TEST_PLUGIN_NAME,
    "throws from run (test plugin)",
    "Lets an exception out of run.",
    0,
    nullptr,
    1,
    kLab,
    1,
    kLab,
    GKD_FILTER_MEDIUM_ONLY,
    run,
};

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
