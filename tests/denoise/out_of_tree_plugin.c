// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
/* A tiny filter plugin built outside plugins/, as a third party would, and in
 * C, to show that <gkdenoise/filter_plugin.h> and its export macro compile as
 * C: out = gain * Lab. The CMake file builds it under several names and API
 * versions to exercise the host's checks, and as "poison", which returns a
 * NaN, "huge_lab", which returns L* = 1e30, and "scribble", which writes a
 * NaN into its input, to exercise gkdenoise's checks of what plugins do;
 * "exits" calls exit(0) in run and "size_two" declares a struct_size of 2. The other
 * TEST_PLUGIN_ switches make the broken plugins a host must survive: one
 * that crashes in run, one declaring a radius range past any int, one whose
 * parameter count runs past its table. */
#include <stdlib.h>

#include <gkdenoise/filter_plugin.h>

/* One entry more than the table holds when TEST_PLUGIN_OVERCOUNTED: zeros,
 * as the memory past a real table may be. */
static const struct {
    gkd_param_desc params[2];
} kTable = {{
    {sizeof(gkd_param_desc), "gain", GKD_PARAM_FLOAT, 1.0, 0.0, 10.0, 1,
     "factor applied to L*, a* and b*"},
#ifdef TEST_PLUGIN_HUGE_RADIUS
    {sizeof(gkd_param_desc), "radius", GKD_PARAM_INT, 1.0, 0.0, 1e300, 0,
     "a window radius no int holds"},
#endif
}};
#if defined(TEST_PLUGIN_HUGE_RADIUS) || defined(TEST_PLUGIN_OVERCOUNTED)
#define NUM_PARAMS 2
#else
#define NUM_PARAMS 1
#endif

static const gkd_layer_desc kLab[] = {{sizeof(gkd_layer_desc), "indirect_lab", 3, 0}};

static int run(const gkd_filter_job* job)
{
    const long n     = (long)job->width * job->height * 3;
    const float* lab = job->inputs[0].pixels;
    float* out       = job->outputs[0].pixels;
    long i;
#ifdef TEST_PLUGIN_CRASH
    /* A bug: a write into the unmapped first page. Not through NULL, which
     * UBSan would report and stop at before the fault happens. */
    if (n > 0) *(volatile float*)(size_t)64 = lab[0];
#endif
    for (i = 0; i < n; ++i) {
        out[i] = (float)job->params[0] * lab[i];
#ifdef TEST_PLUGIN_POISON
        if (i == 3 * 5 + 1) out[i] = 0.0f / 0.0f; /* a bug: one NaN, at pixel 5 */
#endif
#ifdef TEST_PLUGIN_HUGE_LAB
        if (i == 3 * 5) out[i] = 1e30f; /* finite, but no colour: L* = 1e30 */
#endif
        if (i % 4096 == 0 && job->progress &&
            job->progress(job->progress_context, (double)i / n))
            return GKD_RUN_CANCELLED;
    }
#ifdef TEST_PLUGIN_EXIT
    exit(0); /* a bug: ends the host, which has written nothing */
#endif
#ifdef TEST_PLUGIN_SCRIBBLE
    /* A bug: a NaN written into a read-only input, which the host reads again. */
    if (n > 3 * 7) ((float*)lab)[3 * 7] = 0.0f / 0.0f;
#endif
    return GKD_RUN_OK;
}

#ifdef TEST_PLUGIN_STRUCT_SIZE_TWO
#define STRUCT_SIZE 2 /* a bug: a size no descriptor has */
#else
#define STRUCT_SIZE sizeof(gkd_filter_plugin)
#endif

static const gkd_filter_plugin kPlugin = {
    STRUCT_SIZE,
    TEST_PLUGIN_API_VERSION,
    TEST_PLUGIN_NAME,
    "scales Lab by a gain (test plugin)",
    "Multiplies every channel by `gain`.",
    NUM_PARAMS,
    kTable.params,
    1,
    kLab,
    1,
    kLab,
    GKD_FILTER_MEDIUM_ONLY,
    run,
};

GKD_PLUGIN_EXPORT const gkd_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
