// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
/* A plugin as version 1 of the ABI laid it out (the descriptor began with
 * `int api_version`, and had no struct sizes), compiled against a copy of that
 * layout: the host must refuse it naming both versions, not misread it. */
#include <stddef.h>

#include <gkdenoise/filter_plugin.h>

typedef struct v1_param_desc {
    const char* name;
    int type;
    double default_value, min_value, max_value;
    int min_exclusive;
    const char* help;
} v1_param_desc;

typedef struct v1_filter_plugin {
    int api_version;
    const char* name;
    const char* summary;
    const char* help;
    int num_params;
    const v1_param_desc* params;
    int needs_gradient;
    int (*run)(const void* job);
} v1_filter_plugin;

static int run(const void* job)
{
    (void)job;
    return 0;
}

/* As "old_layout_claims_two", the version 1 layout with api_version 2: the
 * host must not read it as a version 2 descriptor, past its end. */
#ifndef V1_CLAIMED_VERSION
#define V1_CLAIMED_VERSION 1
#endif

static const v1_filter_plugin kPlugin = {V1_CLAIMED_VERSION,
                                         TEST_PLUGIN_NAME,
                                         "a version 1 plugin",
                                         "Built against API version 1.",
                                         0,
                                         NULL,
                                         0,
                                         run};

GKD_PLUGIN_EXPORT const v1_filter_plugin* gkd_filter_plugin_entry(void)
{
    return &kPlugin;
}
