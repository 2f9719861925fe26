// Loops over rows or pixels on OIIO's pool, split so that every thread gets
// work whatever the count.
#pragma once

#include <cstdint>

#include <OpenImageIO/parallel.h>

namespace gk {

/// A chunk size that gives about four tasks a thread (`nthreads` 0: the
/// pool's size, which --threads sets). OIIO's own choice, chunk 0 or
/// OIIO::parallel_for, makes tasks of at least 1024 items: a loop over the
/// 400 rows of a 400² frame ran on one thread, and one over the 1080 rows of
/// an HD frame as a task of 1024 rows and one of 56.
int64_t balanced_chunk(int64_t count, int nthreads = 0);

/// Runs `fn(begin, end)` over chunks of [first, last) on `nthreads` threads
/// (0 = the pool's).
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
