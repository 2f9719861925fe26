// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "frame_plan.h"

#include <algorithm>

#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include "common/atomic_output.h"
#include "common/frames.h"
#include "render/exr_camera.h"
#include "render/guides.h"

namespace gk::render_cli {

namespace Strutil = OIIO::Strutil;

/// The outputs of one frame: every wildcard replaced by its number.
Options frame_options(const Options& o, int frame)
{
    Options f = o;
    for (std::string* path :
         {&f.output, &f.deep_output, &f.preview, &f.write_vdb, &f.join_even, &f.join_odd})
        *path = substitute_frame(*path, frame);
    return f;
}

namespace {

void check_writable(const std::string& path)
{
    std::string error;
    if (!path.empty() && !output_is_writable(path, error))
        fail("cannot write '" + path + "': " + error);
}

/// Every output can be written, in a format for it, and no two outputs are
/// one file.
void check_outputs(const Options& o)
{
    const std::vector<std::pair<const char*, const std::string*>> outputs = {
        {"-o", &o.output},
        {"--deep", &o.deep_output},
        {"--preview", &o.preview},
        {"--write-vdb", &o.write_vdb}};
    for (size_t i = 0; i < outputs.size(); ++i) {
        const auto& [flag, path] = outputs[i];
        if (path->empty()) continue;
        check_writable(*path);
        for (size_t j = 0; j < i; ++j)
            if (*outputs[j].second == *path)
                fail(Strutil::fmt::format("{} and {} both name '{}': one would overwrite "
                                          "the other",
                                          outputs[j].first, flag, *path));
    }
    for (const std::string* exr : {&o.output, &o.deep_output})
        if (!exr->empty() && o.sample_half.empty() && !Strutil::iends_with(*exr, ".exr"))
            fail("'" + *exr + "' must end in .exr: gkrender writes OpenEXR layers");
    if (!o.preview.empty() && !OIIO::ImageOutput::create(o.preview))
        fail("--preview '" + o.preview +
             "': no image format is known for its extension (use .png or .jpg)");
}

} // namespace

/// Before any rendering: the outputs of the first and the last frame (the
/// folders of the frames between are theirs).
void check_outputs(const std::vector<int>& frames, const Options& shot)
{
    if (frames.empty()) return check_outputs(shot);
    check_outputs(frame_options(shot, frames.front()));
    if (frames.size() > 1) check_outputs(frame_options(shot, frames.back()));
}

/// One frame's memory, as render() and the writers will hold it.
RenderMemory estimate_memory(const SceneDesc& desc, const Options& o)
{
    const double guide_fields =
        o.guides ? guide_field_bytes(guide_light_directions(desc.lights).size()) : 0;
    return estimate_render_memory(desc.camera.width, desc.camera.height, desc.render.spp,
                                  o.deep_output.empty() ? 0 : o.deep_bins, guide_fields);
}

/// Refuses a render that cannot fit in memory, with the figure, before
/// minutes of work end in std::bad_alloc.
void check_memory(const SceneDesc& desc, const Options& o)
{
    const RenderMemory m = estimate_memory(desc, o);
    const double physical =
        double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
    if (physical > 0 && m.peak() > physical)
        fail(Strutil::fmt::format(
            "a {}x{} render needs about {:.1f} GB ({:.1f} GB of layers, {:.1f} GB of "
            "sample sums, {:.1f} GB of deep samples, {:.1f} GB of guide fields for {} "
            "light directions and {:.1f} GB for writing), and this machine has {:.1f} "
            "GB: lower --res{}",
            desc.camera.width, desc.camera.height, m.peak() / 1e9, m.film / 1e9,
            m.sample_sums / 1e9, m.deep_samples / 1e9, m.guide_fields / 1e9,
            o.guides ? guide_light_directions(desc.lights).size() : 0, m.flat_copy / 1e9,
            physical / 1e9, o.deep_output.empty() ? "" : " or --deep-bins"));
}

/// The frames to render: --frames, else the scene's own range where -o has
/// a frame wildcard; none for a still.
std::vector<int> frames_to_render(const Options& o, const SceneDesc& desc)
{
    std::string pattern, inline_range;
    const bool wildcard = frame_pattern(o.output, pattern, inline_range) ||
                          frame_pattern(o.write_vdb, pattern, inline_range);
    std::string range = o.frames;
    if (range.empty() && desc.animated()) {
        if (desc.render.frames.empty() || !wildcard)
            fail(Strutil::fmt::format(
                "'{}' is a shot{}: pass --frames N for one frame, or --frames RANGE with "
                "-o NAME.####.exr",
                desc.name,
                desc.render.frames.empty() ? ""
                                           : " (frames " + desc.render.frames + ")"));
        range = desc.render.frames;
    }
    if (range.empty()) {
        if (wildcard)
            fail("the outputs have a frame wildcard, but the scene is a still: pass "
                 "--frames");
        return {};
    }
    std::vector<int> frames;
    std::string error;
    if (!parse_frames(range, frames, error)) fail("--frames: " + error);
    if (frames.size() > 1)
        for (const std::string* path : {&o.output, &o.deep_output, &o.preview,
                                        &o.write_vdb, &o.join_even, &o.join_odd})
            if (!path->empty() && !frame_pattern(*path, pattern, inline_range))
                fail(Strutil::fmt::format(
                    "--frames {} renders {} frames, but '{}' has no frame wildcard, so "
                    "each would overwrite the last: name it like shot.####.exr",
                    range, frames.size(), *path));
    return frames;
}

/// --camera-from: another renderer's camera replaces the scene's. In a shot
/// each frame's file is a camera key at that frame, so that the motion
/// layers follow the camera too (before the first frame and after the last,
/// keys hold).
void take_cameras_from_exr(SceneDesc& desc, const Options& o,
                           const std::vector<int>& frames)
{
    if (o.camera_from.empty()) return;
    std::string pattern, inline_range;
    const bool wildcard = frame_pattern(o.camera_from, pattern, inline_range);
    desc.camera_keys    = {};
    if (!wildcard) {
        desc.camera = read_exr_camera(o.camera_from);
        validate_scene(desc);
        return;
    }
    if (frames.empty())
        fail("--camera-from '" + o.camera_from +
             "' has a frame wildcard, but the scene is a still: pass --frames");
    // The motion layers of frame f look at the cameras of f - 1 and f + 1:
    // key them too where their files exist, so that a frame rendered alone
    // (a farm task) gets the motion it gets inside the whole range.
    std::vector<int> keyed = frames;
    for (int frame : frames)
        for (int neighbour : {frame - 1, frame + 1})
            if (OIIO::Filesystem::exists(substitute_frame(o.camera_from, neighbour)))
                keyed.push_back(neighbour);
    std::sort(keyed.begin(), keyed.end());
    keyed.erase(std::unique(keyed.begin(), keyed.end()), keyed.end());
    // The first rendered frame sets the size. A neighbour that is no camera
    // of this shot (a slate, a file still being written, another size) is
    // left out: the motion towards it then holds.
    const int first  = *std::min_element(frames.begin(), frames.end());
    desc.camera      = read_exr_camera(substitute_frame(o.camera_from, first));
    CameraKeys& keys = desc.camera_keys;
    for (int frame : keyed) {
        const bool neighbour =
            std::find(frames.begin(), frames.end(), frame) == frames.end();
        const std::string path = substitute_frame(o.camera_from, frame);
        CameraDesc camera;
        try {
            camera = read_exr_camera(path);
        } catch (const std::exception&) {
            if (neighbour) continue;
            throw;
        }
        const bool other_size =
            camera.width != desc.camera.width || camera.height != desc.camera.height;
        if (other_size && neighbour) continue;
        if (other_size)
            fail(Strutil::fmt::format("--camera-from: '{}' is {}x{}, but frame {} was "
                                      "{}x{}: the frames of a shot have one size",
                                      path, camera.width, camera.height, first,
                                      desc.camera.width, desc.camera.height));
        keys.position.add(frame, camera.position);
        keys.target.add(frame, camera.target);
        keys.up.add(frame, camera.up);
        keys.fov_degrees.add(frame, camera.fov_degrees);
    }
    validate_scene(desc);
}

/// Before frame one: every frame's VDB of a sequence is there.
void check_sequence_files(const SceneDesc& desc, const std::vector<int>& frames)
{
    if (desc.medium.type != "vdb" || desc.medium.grid_data || desc.grid_for_frame) return;
    for (int frame : frames) {
        const std::string path = substitute_frame(desc.medium.vdb_path, frame);
        if (!OIIO::Filesystem::exists(path))
            fail(Strutil::fmt::format("{}: frame {} needs the VDB '{}', which does not "
                                      "exist (medium.vdb is '{}')",
                                      desc.name, frame, path, desc.medium.vdb_path));
    }
}

/// Before frame one: --join-halves' files of every frame are there.
void check_half_inputs(const Options& o, const std::vector<int>& frames)
{
    if (o.join_even.empty()) return;
    for (int frame : frames.empty() ? std::vector<int>{-1} : frames) {
        const Options f = frame < 0 ? o : frame_options(o, frame);
        for (const std::string* path : {&f.join_even, &f.join_odd})
            if (!OIIO::Filesystem::exists(*path))
                fail(Strutil::fmt::format(
                    "--join-halves: '{}'{} does not exist (render "
                    "it with --sample-half {})",
                    *path, frame < 0 ? "" : Strutil::fmt::format(" (frame {})", frame),
                    path == &f.join_even ? "a" : "b"));
    }
}

} // namespace gk::render_cli
