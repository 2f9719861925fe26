// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The SDK's standard-library helpers, included as an out-of-tree plugin
// includes them.
#include <gkdenoise/plugin_sdk/pixel_region.h>
#include <gkdenoise/plugin_sdk/plugin_job.h>
