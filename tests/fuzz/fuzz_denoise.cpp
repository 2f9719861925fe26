// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// libFuzzer target: an EXR file through gkdenoise's whole --denoise chain
// (reading, layer lookup and checks, Lab, the filters, the blend, the write),
// run in process as the command line runs it. A bad file must be refused
// with a message; nothing may crash, hang or allocate without bound.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <dlfcn.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>

#include "cli/session.h"

namespace {

/// Images above this are skipped: the size check that refuses what cannot
/// fit in memory is tested elsewhere, and big inputs only slow the search.
constexpr size_t kMaxDecodedBytes = size_t(16) << 20;

bool small_enough(const std::string& path)
{
    auto input = OIIO::ImageInput::open(path);
    if (!input) return true; // unreadable: gkdenoise must refuse it cleanly
    const OIIO::ImageSpec& spec = input->spec();
    return spec.image_bytes(true) <= kMaxDecodedBytes && spec.width <= 4096 &&
           spec.height <= 4096;
}

} // namespace

// Each run loads and unloads the filter plugins; libFuzzer keeps reading the
// coverage counters of a module after dlclose unmaps them. Loading every
// plugin once with RTLD_NODELETE keeps them mapped for the whole process.
extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    std::vector<std::string> modules;
    OIIO::Filesystem::get_directory_entries(gk::PluginRegistry::builtin_folder(),
                                            modules);
    for (const std::string& module : modules)
        if (OIIO::Filesystem::extension(module) == ".so")
            dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    // A fresh name per input: OIIO's caches key files by name.
    static int count       = 0;
    const std::string stem = "/tmp/gk_fuzz_denoise_" + std::to_string(::getpid()) + "_" +
                             std::to_string(count++);
    const std::string in = stem + ".exr", out = stem + "_out.exr";
    std::ofstream(in, std::ios::binary)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    if (small_enough(in)) {
        gk::cli::Session session({"gkdenoise", "-q", in, "--denoise", "-o", out});
        session.run();
    }
    OIIO::ImageCache::create(true)->invalidate(OIIO::ustring(in));
    std::remove(in.c_str());
    std::remove(out.c_str());
    return 0;
}
