// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Freed image buffers kept for the next ones, instead of returned to the
// kernel and faulted in again.
#pragma once

#include <cstddef>
#include <new>

namespace gk {

/// From now on, large blocks come from malloc's heap rather than from
/// mappings of their own, and the heap is not given back while the program
/// runs. A --denoise step allocates and frees many frame-sized planes in
/// turn; with glibc's defaults each is a fresh mapping whose every 4 KiB page
/// faults on first touch, and with this they reuse each other's memory: the
/// 2K step's faults halve and it runs about 18 % faster. gkdenoise calls it
/// once its first input is read, not at start: the reader's many buffers in
/// the heap left gaps that raised the 4K peak by 16 MiB. No-op where the C
/// library is not glibc.
void reuse_freed_memory();

/// Faults in `bytes` of free heap on OIIO's threads and leaves them free, so
/// that the allocations of that much which follow get memory already mapped.
/// A vector zeroes its memory on one thread, and at 2K the first touch of the
/// layers read out of the frame, 200 MB, took 0.145 s of a 0.23 s stage.
/// Only once reuse_freed_memory() is in effect (otherwise a no-op: the block
/// would be unmapped when freed). It maps no more than those allocations
/// would, so the peak is unchanged. The 2 MB stretches of it that had no page
/// mapped get huge pages (at 4K the step ran 20 % faster; docs/benchmarks.md).
void fault_in_heap(size_t bytes);

/// Pages mapped for one block and unmapped when it is freed, never the heap:
/// for a small buffer made among frame-sized planes. Once
/// reuse_freed_memory() is in effect, a 2 MB block from the heap can split
/// the free space that a 64 MB plane would have reused, and the heap then
/// grows by a plane (a 2 MB map of the pixels a 4K filter uses raised the
/// peak by 60 MB).
void* map_pages(size_t bytes);
void unmap_pages(void* block, size_t bytes);

template <class T>
struct PageAllocator {
    using value_type = T;
    PageAllocator()  = default;
    template <class U>
    PageAllocator(const PageAllocator<U>&)
    {
    }
    T* allocate(size_t n) { return static_cast<T*>(map_pages(n * sizeof(T))); }
    void deallocate(T* p, size_t n) { unmap_pages(p, n * sizeof(T)); }
    template <class U>
    bool operator==(const PageAllocator<U>&) const
    {
        return true;
    }
    template <class U>
    bool operator!=(const PageAllocator<U>&) const
    {
        return false;
    }
};

} // namespace gk
