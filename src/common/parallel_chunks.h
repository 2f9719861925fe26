// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Loops over rows or pixels on OIIO's pool, split so that every thread gets
// work whatever the count.
#pragma once

#include <cstdint>

#include <OpenImageIO/parallel.h>

namespace gk {

/// The threads a --threads N gets: N, but no more than the cores this
/// process may run on (its affinity mask), and 0 stays 0 ("all"). Threads
/// beyond the cores only contend: 4096 made a 1 spp 16x16 render take over
/// 180 s instead of 2 s, the guides' sweeps starting a parallel loop per
/// step over all of them.
int usable_threads(int requested);

/// A chunk size that gives about four tasks to each of `nthreads` threads
/// (0: the pool's workers and the caller, as --threads sets them), or the
/// whole count when called from a pool worker, where OIIO runs it on that
/// thread alone. OIIO's own choice comes from paropt's minimum of 1024 items
/// a task, which OIIO::parallel_for and a paropt made from a thread count
/// apply: a loop over the 400 rows of a 400² frame ran as one task, one over
/// an HD frame's 1080 rows as a task of 1024 and one of 56.
int64_t balanced_chunk(int64_t count, int nthreads = 0);

/// Runs `fn(begin, end)` over chunks of [first, last) on OIIO's pool.
/// `nthreads` (0 = the pool's size) sizes the split; the pool's size, which
/// --threads sets, bounds the threads.
template <class RangeFn>
void parallel_chunks(int64_t first, int64_t last, const RangeFn& fn, int nthreads = 0)
{
    OIIO::parallel_for_chunked(
        first, last, balanced_chunk(last - first, nthreads),
        [&](int64_t begin, int64_t end) { fn(begin, end); }, OIIO::paropt(nthreads));
}

/// Runs `fn(i)` for every i in [first, last) on `nthreads` threads (0 = the
/// pool's).
template <class IndexFn>
void parallel_each(int64_t first, int64_t last, const IndexFn& fn, int nthreads = 0)
{
    parallel_chunks(
        first, last,
        [&](int64_t begin, int64_t end) {
            for (int64_t i = begin; i < end; ++i)
                fn(i);
        },
        nthreads);
}

} // namespace gk
