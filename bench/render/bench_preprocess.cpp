// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkrender's preprocessing of a large VDB, stage by stage: reading the file,
// the density grid (finite check, NanoVDB conversion, majorants, minorants)
// and the surface mask, on 1 thread and on all the threads asked for, in the
// same run.
//
//   build/bin/bench_preprocess [--res 512] [--reps 5] [--threads 2] [--vdb FILE]
//
// Without --vdb it voxelises the built-in cloud at --res voxels along its
// longest axis once and caches it in out/bench/cloud_<res>.vdb (never
// committed). Prints the median and range of each stage.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <openvdb/io/File.h>
#include <tbb/task_arena.h>

#include "render/density_grid.h"
#include "render/procedural_scenes.h"
#include "render/surface_mask.h"

using namespace gk;

namespace {

double seconds(const std::function<void()>& work)
{
    const auto start = std::chrono::steady_clock::now();
    work();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
        .count();
}

struct Stats {
    double median, lo, hi;
};

Stats stats(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return {v[v.size() / 2], v.front(), v.back()};
}

std::string cached_cloud(int res)
{
    const std::string path = "out/bench/cloud_" + std::to_string(res) + ".vdb";
    if (std::filesystem::exists(path)) return path;
    std::filesystem::create_directories("out/bench");
    std::fprintf(stderr, "voxelising the built-in cloud at %d^3 into %s...\n", res,
                 path.c_str());
    openvdb::FloatGrid::Ptr grid = make_builtin_grid("cloud", res);
    openvdb::io::File file(path);
    file.write({grid});
    file.close();
    return path;
}

} // namespace

int main(int argc, char** argv)
{
    int res = 512, reps = 5, threads = 2;
    std::string vdb;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string flag = argv[i], value = argv[i + 1];
        if (flag == "--res")
            res = std::atoi(value.c_str());
        else if (flag == "--reps")
            reps = std::atoi(value.c_str());
        else if (flag == "--threads")
            threads = std::atoi(value.c_str());
        else if (flag == "--vdb")
            vdb = value;
        else {
            std::fprintf(stderr,
                         "usage: bench_preprocess [--res N] [--reps N] [--threads N] "
                         "[--vdb FILE]\n");
            return 1;
        }
    }
    if (vdb.empty()) vdb = cached_cloud(res);
    openvdb::FloatGrid::Ptr grid;
    std::printf("%s\n", vdb.c_str());
    for (int n : {1, threads}) {
        tbb::task_arena arena(n);
        std::vector<double> read, density, mask;
        for (int r = 0; r < reps; ++r)
            arena.execute([&] {
                read.push_back(
                    seconds([&] { grid = read_density_grid(vdb, "density"); }));
                std::shared_ptr<DensityGrid> built;
                density.push_back(
                    seconds([&] { built = std::make_shared<DensityGrid>(*grid); }));
                mask.push_back(seconds([&] { SurfaceMask surface(built, 0.1f); }));
            });
        std::printf("%d thread(s), %zu active voxels, %d reps:\n", n,
                    size_t(grid->activeVoxelCount()), reps);
        for (const auto& [name, v] : {std::pair{"read VDB", read},
                                      {"density grid", density},
                                      {"surface mask", mask}}) {
            const Stats s = stats(v);
            std::printf("  %-14s median %.3f s (%.3f..%.3f)\n", name, s.median, s.lo,
                        s.hi);
        }
    }
    return 0;
}
