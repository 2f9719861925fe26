// The image being made: per-pixel AOVs in the layout gkrender writes (see
// docs/aovs.md). Each pixel is written by exactly one thread.
#pragma once

#include <vector>

#include "geometry.h"

namespace gk {

/// One depth bin of one pixel for deep output: premultiplied colour of the
/// light that scattered first inside [z, z_back), as seen unoccluded.
struct DeepSample {
    float z, z_back, alpha;
    RGB beauty, direct, indirect;
};

struct Film {
    Film(int w, int h, bool keep_deep);

    int width, height;
    std::vector<float> rgba;                   // 4 per pixel
    std::vector<RGB> direct, indirect;         // 1 per pixel
    std::vector<float> mask, depth;            // 1 per pixel
    std::vector<Vec3> gradient;                // unit or zero
    std::vector<RGB> variance;                 // of the pixel mean of the beauty
    std::vector<RGB> indirect_variance;        // of the pixel mean of the indirect
    std::vector<std::vector<DeepSample>> deep; // empty unless keep_deep

    size_t index(int x, int y) const { return size_t(y) * width + x; }
};

} // namespace gk
