// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/parallel_chunks.h"

#include <algorithm>
#include <thread>

#include <sched.h>

namespace gk {

int usable_threads(int requested)
{
    if (requested <= 0) return 0;
    cpu_set_t mask;
    CPU_ZERO(&mask);
    int cores = ::sched_getaffinity(0, sizeof mask, &mask) == 0
                    ? CPU_COUNT(&mask)
                    : int(std::thread::hardware_concurrency());
    return std::min(requested, std::max(1, cores));
}

int64_t balanced_chunk(int64_t count, int nthreads)
{
    constexpr int64_t kTasksPerThread = 4; // slack for a thread that starts late
    if (OIIO::default_thread_pool()->is_worker()) return std::max<int64_t>(1, count);
    // The pool's workers and the calling thread.
    const int threads = nthreads > 0 ? nthreads : OIIO::default_thread_pool()->size() + 1;
    const int64_t tasks = kTasksPerThread * threads;
    return std::max<int64_t>(1, (count + tasks - 1) / tasks);
}

} // namespace gk
