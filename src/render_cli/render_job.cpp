// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "render_job.h"

#include <chrono>
#include <cstdio>

#include <OpenImageIO/strutil.h>
#include <openvdb/io/File.h>

#include "common/atomic_output.h"
#include "common/frames.h"
#include "common/image_check.h"
#include "common/interrupt.h"
#include "common/peak_memory.h"
#include "frame_plan.h"
#include "render/aov_output.h"
#include "render/exr_camera.h"
#include "render/half_render.h"
#include "render/procedural_scenes.h"
#include "render/renderer.h"
#include "render/vdb_file_check.h"

namespace gk::render_cli {

namespace Strutil = OIIO::Strutil;

namespace {

constexpr int kInterrupted = 130; // the shell's status for SIGINT

SceneDesc load_scene(const Options& o)
{
    SceneDesc desc = Strutil::ends_with(o.scene, ".json") ? load_scene_file(o.scene)
                                                          : builtin_scene(o.scene);
    if (o.width > 0) {
        desc.camera.width  = o.width;
        desc.camera.height = o.height;
    }
    if (o.spp > 0) desc.render.spp = o.spp;
    if (o.seed >= 0) desc.render.seed = uint64_t(o.seed);
    if (o.max_depth > 0) desc.render.max_depth = o.max_depth;
    if (o.transparent) desc.render.transparent = true;
    validate_scene(desc);
    return desc;
}

void write_vdb(const SceneDesc& desc, const std::string& path)
{
    openvdb::FloatGrid::Ptr grid = desc.medium.grid_data;
    if (!grid) grid = read_density_grid(desc.medium.vdb_path, desc.medium.grid);
    std::string temp = temporary_sibling(path), error;
    try {
        openvdb::io::File file(temp);
        file.write({grid});
        file.close();
    } catch (const std::exception& e) {
        discard_temporary(temp);
        fail("cannot write '" + path + "': " + e.what());
    }
    // OpenVDB does not check its stream: a full disk shows as a file shorter
    // than its grid descriptors say.
    auto whole = [](const std::string& written, std::string& problem) {
        try {
            check_vdb_file(written);
            return true;
        } catch (const std::exception& e) {
            problem = e.what();
            return false;
        }
    };
    if (!commit_temporary(temp, path, error, whole)) fail(error);
}

/// The flat file, the deep file and the preview land all or none.
bool write_outputs(const Options& o, const Film& film, const OutputMetadata& meta,
                   std::string& error)
{
    OutputBatch batch;
    auto failed = [&](const std::string& path) {
        error = "cannot write '" + path + "': " + error;
        return false;
    };
    FlatOutputOptions flat;
    flat.half_colour     = o.half;
    flat.compression     = o.compression;
    flat.guides          = o.guides;
    flat.noise_free_only = o.guides_only;
    flat.motion          = meta.frame >= 0;
    flat.layer_prefix    = o.layer_prefix;
    if (!write_flat_exr(film, batch.add(o.output, check_image_file), meta, flat, error))
        return failed(o.output);
    if (!o.deep_output.empty() &&
        !write_deep_exr(film, batch.add(o.deep_output, check_image_file), meta, error))
        return failed(o.deep_output);
    if (!o.preview.empty() &&
        !write_preview_png(film, batch.add(o.preview, check_image_file), error))
        return failed(o.preview);
    return batch.commit(error);
}

RenderOptions render_options(const Options& o, const InterruptRequest& interrupt)
{
    RenderOptions ro;
    ro.threads         = o.threads;
    ro.progress        = !o.quiet;
    ro.deep            = !o.deep_output.empty();
    ro.deep_bins       = o.deep_bins;
    ro.guides          = o.guides;
    ro.noise_free_only = o.guides_only;
    ro.stop            = &interrupt.flag();
    return ro;
}

/// --sample-half: traces one half of the frame's samples and writes their
/// sums. A half stopped early is of no use to a join, so it writes nothing.
bool render_half(const Options& o, const SceneDesc& desc, const Scene& scene, int frame,
                 const InterruptRequest& interrupt)
{
    const auto half = o.sample_half == "a" ? SampleSums::kEven : SampleSums::kOdd;
    if (scene.render.spp < 2)
        fail(Strutil::fmt::format("--sample-half needs at least 2 spp (the odd half of a "
                                  "{} spp render has no samples)",
                                  scene.render.spp));
    const SampleSums sums = trace_samples(scene, render_options(o, interrupt), half);
    if (interrupt.requested()) {
        std::fprintf(stderr,
                     "gkrender: interrupted after %d of %d samples per pixel; a half "
                     "render must be whole to be joined, so %s was not written\n",
                     sums.samples_per_pixel, scene.render.spp, o.output.c_str());
        return false;
    }
    HalfRenderHeader header = half_render_header(desc, scene, frame, sums);
    header.attributes       = o.attributes;
    OutputBatch batch;
    std::string error;
    auto whole = [](const std::string& written, std::string& problem) {
        return half_file_is_whole(written, problem);
    };
    if (!write_half_sums(sums, header, batch.add(o.output, whole), error) ||
        !batch.commit(error))
        fail("cannot write '" + o.output + "': " + error);
    if (!o.quiet)
        std::fprintf(stderr, "gkrender: half %s of %s, %d of %d spp -> %s\n",
                     o.sample_half.c_str(), scene.name.c_str(),
                     sums.samples_per_pixel / 2 +
                         (half == SampleSums::kEven ? sums.samples_per_pixel % 2 : 0),
                     scene.render.spp, o.output.c_str());
    return true;
}

/// The film of one frame: traced here, or joined from its two half renders.
Film trace_or_join(const Options& o, const SceneDesc& desc, const Scene& scene, int frame,
                   const RenderOptions& ro)
{
    if (o.join_even.empty()) return render(scene, ro);
    SampleSums sums;
    std::string error;
    if (!read_half_renders(o.join_even, o.join_odd, render_key(desc, scene, frame), sums,
                           error))
        fail(error);
    return develop(scene, std::move(sums), ro);
}

/// Renders and writes one still or one frame of a shot (frame < 0: a still).
/// A first Ctrl-C meanwhile ends the render after the pass in progress and
/// lets the outputs be written, with their true spp; a second ends the
/// program. False where that happened: no further frame should be rendered.
bool render_frame(const Options& o, const SceneDesc& desc, int frame,
                  const InterruptRequest& interrupt)
{
    const Scene scene = frame < 0 ? make_scene(desc) : make_frame_scene(desc, frame);
    if (!o.sample_half.empty()) return render_half(o, desc, scene, frame, interrupt);
    auto start = std::chrono::steady_clock::now();
    Film film  = trace_or_join(o, desc, scene, frame, render_options(o, interrupt));
    double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    const int spp = film.samples_per_pixel;
    OutputMetadata meta{desc.name,
                        spp,
                        scene.render.seed,
                        secs,
                        scene.render.transparent,
                        frame,
                        scene.render.spp,
                        exr_camera_matrices(scene.camera),
                        o.attributes};
    std::string error;
    if (!write_outputs(o, film, meta, error))
        fail(error.empty() ? "writing the outputs failed" : error);
    const std::string what =
        desc.name + (frame < 0 ? "" : Strutil::fmt::format(" frame {}", frame));
    if (interrupt.requested()) {
        std::fprintf(stderr,
                     "gkrender: %s was interrupted after %d of %d samples per pixel; "
                     "wrote what was rendered to %s (gkrender:spp %d)\n",
                     what.c_str(), spp, scene.render.spp, o.output.c_str(), spp);
        return false;
    }
    if (!o.quiet)
        std::fprintf(stderr,
                     "gkrender: %s %dx%d, %d spp in %.2fs (%.0f camera paths/s) -> %s\n",
                     what.c_str(), film.width, film.height, spp, secs,
                     double(film.width) * film.height * spp / secs, o.output.c_str());
    return true;
}

/// --runstats: the measured peak beside the estimate check_memory used, so
/// that the estimate can be checked (tests/cli/test_gkrender_memory.cpp).
void print_runstats(const SceneDesc& desc, const Options& o, double seconds)
{
    const RenderMemory m  = estimate_memory(desc, o);
    constexpr double kMiB = 1024.0 * 1024.0;
    std::fprintf(stderr,
                 "gkrender: %.3fs, peak memory %.1f MB, estimated %.1f MB a frame "
                 "(layers %.1f, sample sums %.1f, deep samples %.1f, guide fields %.1f, "
                 "flat writer %.1f) besides the program and the medium\n",
                 seconds, peak_resident_bytes() / kMiB, m.peak() / kMiB, m.film / kMiB,
                 m.sample_sums / kMiB, m.deep_samples / kMiB, m.guide_fields / kMiB,
                 m.flat_copy / kMiB);
}

} // namespace

/// Every frame, or the still; the exit status.
int render_all(const Options& o)
{
    const auto start = std::chrono::steady_clock::now();
    // From the start: a Ctrl-C while the scene and its VDB load is a request
    // too, and the frame then renders its first pass and is written.
    InterruptRequest interrupt(
        "\ngkrender: interrupted: finishing the pass in progress and writing what was "
        "rendered (Ctrl-C again to quit at once, writing nothing)\n");
    SceneDesc desc                = load_scene(o);
    const std::vector<int> frames = frames_to_render(o, desc);
    take_cameras_from_exr(desc, o, frames);
    check_outputs(frames, o);
    check_memory(desc, o);
    check_sequence_files(desc, frames);
    check_half_inputs(o, frames);
    auto finished = [&](int status) {
        if (o.runstats)
            print_runstats(
                desc, o,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                    .count());
        return status;
    };
    // A Ctrl-C during an export (--write-vdb) ends the run once the file in
    // progress is written: there is no pass to finish.
    auto exported_then_stopped = [&](const SceneDesc& at, const std::string& path) {
        if (path.empty()) return false;
        write_vdb(at, path);
        if (!interrupt.requested()) return false;
        std::fprintf(stderr, "gkrender: interrupted after writing %s\n", path.c_str());
        return true;
    };
    if (frames.empty()) {
        if (exported_then_stopped(desc, o.write_vdb)) return finished(kInterrupted);
        if (!o.output.empty() && !render_frame(o, desc, -1, interrupt))
            return finished(kInterrupted);
        return finished(0);
    }
    for (int frame : frames) {
        const Options f = frame_options(o, frame);
        if (!f.write_vdb.empty() &&
            exported_then_stopped(scene_at_frame(desc, frame), f.write_vdb))
            return finished(kInterrupted);
        if (!f.output.empty() && !render_frame(f, desc, frame, interrupt)) {
            if (frame != frames.back())
                std::fprintf(stderr, "gkrender: the frames after %d were not rendered\n",
                             frame);
            return finished(kInterrupted);
        }
    }
    return finished(0);
}

} // namespace gk::render_cli
