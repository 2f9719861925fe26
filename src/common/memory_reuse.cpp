#include "common/memory_reuse.h"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gk {

void reuse_freed_memory()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_MAX, 0);             // no block gets a mapping of its own
    mallopt(M_TRIM_THRESHOLD, INT_MAX); // and the heap's free top stays
#endif
}

} // namespace gk
