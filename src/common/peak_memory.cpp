// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/peak_memory.h"

#include <sys/resource.h>

namespace gk {

double peak_resident_bytes()
{
    struct rusage usage {};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) * 1024.0; // kB on Linux
}

} // namespace gk
