// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/memory_reuse.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include <sys/mman.h>
#include <unistd.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "common/parallel_chunks.h"

namespace gk {

namespace {

std::atomic<bool> reusing{false};

/// Asks for huge pages on the 2 MB stretches of [block, block + bytes) that
/// have no page resident yet (x86-64's huge page; elsewhere a no-op). Memory
/// the process never touched faulted in slowly on our 2-core VM (872 MB in
/// 0.67-0.79 s at 4K), and a huge page takes one fault where 4 KiB pages take
/// 512. Stretches with pages already, as most of a 2K frame's are (heap the
/// EXR reader freed), keep them: advised too, they doubled the 2K fault-in.
/// Where THP's defrag is "madvise", a fault here may stall on compaction; a
/// hint that cannot be given (no memory for the map) is skipped.
void advise_huge_pages_where_unmapped(char* block, size_t bytes)
{
#if defined(MADV_HUGEPAGE) && defined(__x86_64__)
    constexpr uintptr_t kHuge = uintptr_t(2) << 20;
    const uintptr_t begin     = (uintptr_t(block) + kHuge - 1) & ~(kHuge - 1);
    const uintptr_t end       = (uintptr_t(block) + bytes) & ~(kHuge - 1);
    const long page           = sysconf(_SC_PAGESIZE);
    if (end <= begin || page <= 0 || kHuge % uintptr_t(page) != 0) return;
    const size_t per_huge = kHuge / size_t(page);
    std::vector<unsigned char, PageAllocator<unsigned char>> resident;
    try {
        resident.resize((end - begin) / size_t(page));
    } catch (const std::bad_alloc&) {
        return;
    }
    if (mincore(reinterpret_cast<void*>(begin), end - begin, resident.data()) != 0)
        return;
    auto untouched = [&](size_t h) {
        const auto first = resident.begin() + ptrdiff_t(h * per_huge);
        return std::none_of(first, first + ptrdiff_t(per_huge),
                            [](unsigned char r) { return r & 1; });
    };
    const size_t stretches = (end - begin) / kHuge;
    for (size_t h = 0; h < stretches;) {
        if (!untouched(h)) {
            ++h;
            continue;
        }
        const size_t first = h;
        while (h < stretches && untouched(h))
            ++h;
        madvise(reinterpret_cast<void*>(begin + first * kHuge), (h - first) * kHuge,
                MADV_HUGEPAGE);
    }
#else
    (void)block;
    (void)bytes;
#endif
}

} // namespace

void reuse_freed_memory()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_MAX, 0); // no block gets a mapping of its own
    // And the heap's free top stays: -1 turns trimming off (mallopt(3)). A
    // threshold of INT_MAX, mallopt's largest, is 2 GiB, and the 4K volume
    // filter frees more than that at the top after its first light: the
    // second faulted its 2.3 GB in again, and the 4K step ran 1.1x linear.
    mallopt(M_TRIM_THRESHOLD, -1);
    reusing = true;
#endif
}

void fault_in_heap(size_t bytes)
{
    if (!reusing || bytes == 0) return;
    auto* block = static_cast<volatile char*>(std::malloc(bytes));
    if (!block) return;
    advise_huge_pages_where_unmapped(const_cast<char*>(block), bytes);
    constexpr int64_t kPage = 4096;
    parallel_chunks(0, int64_t(bytes), [&](int64_t b, int64_t e) {
        // Each page once: its first byte belongs to one chunk.
        for (int64_t i = (b + kPage - 1) / kPage * kPage; i < e; i += kPage)
            block[i] = 0;
    });
    std::free(const_cast<char*>(block));
}

void* map_pages(size_t bytes)
{
    void* block =
        mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (block == MAP_FAILED) throw std::bad_alloc();
    return block;
}

void unmap_pages(void* block, size_t bytes)
{
    munmap(block, bytes);
}

} // namespace gk
