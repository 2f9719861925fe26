#include "common/memory_reuse.h"

#include <atomic>
#include <climits>
#include <cstdlib>

#include <sys/mman.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "common/parallel_chunks.h"

namespace gk {

namespace {
std::atomic<bool> reusing{false};
}

void reuse_freed_memory()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_MAX, 0);             // no block gets a mapping of its own
    mallopt(M_TRIM_THRESHOLD, INT_MAX); // and the heap's free top stays
    reusing = true;
#endif
}

void fault_in_heap(size_t bytes)
{
    if (!reusing || bytes == 0) return;
    auto* block = static_cast<volatile char*>(std::malloc(bytes));
    if (!block) return;
    constexpr int64_t kPage = 4096;
    parallel_chunks(0, int64_t(bytes), [&](int64_t b, int64_t e) {
        for (int64_t i = b / kPage * kPage; i < e; i += kPage)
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
