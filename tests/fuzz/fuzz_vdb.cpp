// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// libFuzzer target: the VDB loader. The input is written to a file and read
// as gkrender reads a scene's VDB; a bad file must be a std::runtime_error
// with a message, never a crash or a huge allocation (the corpus holds a
// 713-byte file with an active 8192^3 tile).
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "render/density_grid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const std::string path =
        "/tmp/gk_fuzz_vdb_" + std::to_string(::getpid()) + ".vdb";
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    try {
        auto grid = gk::read_density_grid(path, "density");
        // Conversion takes time in the active box's volume: small boxes are
        // converted, and boxes past DensityGrid's limit (tile bombs, far-apart
        // voxels), which it must refuse at once.
        const double volume =
            grid ? double(grid->evalActiveVoxelBoundingBox().volume()) : 0;
        const double most_voxels = double(gk::DensityGrid::kMostCells) * 512;
        if (grid && (volume < 1 << 21 || volume > 2 * most_voxels))
            gk::DensityGrid converted(*grid);
    } catch (const std::exception&) {
    }
    return 0;
}
