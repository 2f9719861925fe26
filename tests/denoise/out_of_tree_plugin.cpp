// A tiny filter plugin built outside plugins/, as a third party would:
// out = gain * Lab. The CMake file builds it under several names and API
// versions to exercise the host's checks.
#include <gkdenoise/filter_plugin.h>

namespace {

const gkd_param_desc kParams[] = {
    {"gain", GKD_PARAM_FLOAT, 1.0, 0.0, 10.0, 1, "factor applied to L*, a* and b*"},
};

int run(const gkd_filter_job* job)
{
    const long n = long(job->width) * job->height * 3;
    for (long i = 0; i < n; ++i)
        job->out[i] = float(job->params[0]) * job->lab[i];
    return 0;
}

const gkd_filter_plugin kPlugin = {
    TEST_PLUGIN_API_VERSION,
    TEST_PLUGIN_NAME,
    "scales Lab by a gain (test plugin)",
    "Multiplies every channel by `gain`.",
    1,
    kParams,
    0,
    run,
};

} // namespace

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
