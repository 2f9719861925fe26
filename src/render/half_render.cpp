// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "half_render.h"

#include <fstream>
#include <iterator>

#include <OpenImageIO/strutil.h>

namespace gk {

namespace Strutil = OIIO::Strutil;

namespace {

/// FNV-1a of a file's bytes, or of `name` for a built-in scene.
uint64_t content_hash(const std::string& name)
{
    std::ifstream in(name, std::ios::binary);
    std::string bytes = in ? std::string(std::istreambuf_iterator<char>(in), {}) : name;
    uint64_t hash     = 14695981039346656037ull;
    for (unsigned char c : bytes)
        hash = (hash ^ c) * 1099511628211ull;
    return hash;
}

std::string ray_text(const Ray& ray)
{
    return Strutil::fmt::format("{:.9g},{:.9g},{:.9g}/{:.9g},{:.9g},{:.9g}", ray.origin.x,
                                ray.origin.y, ray.origin.z, ray.direction.x,
                                ray.direction.y, ray.direction.z);
}

/// The part of `key` after "name=", up to the next space.
std::string key_field(const std::string& key, const std::string& name)
{
    const size_t at = key.find(name + "=");
    if (at == std::string::npos) return "?";
    const size_t from = at + name.size() + 1;
    return key.substr(from, key.find(' ', from) - from);
}

/// The fields in which two keys differ, for the message.
std::string key_difference(const std::string& have, const std::string& want)
{
    std::string out;
    for (const char* name : {"scene", "hash", "size", "spp", "seed", "max_depth",
                             "background", "frame", "camera"})
        if (key_field(have, name) != key_field(want, name))
            out +=
                Strutil::fmt::format("{}{} is {}, not {}", out.empty() ? "" : "; ", name,
                                     key_field(have, name), key_field(want, name));
    return out.empty() ? "their keys differ" : out;
}

} // namespace

std::string render_key(const SceneDesc& desc, const Scene& scene, int frame)
{
    const int w = scene.camera.width(), h = scene.camera.height();
    return Strutil::fmt::format(
        "scene={} hash={:016x} size={}x{} spp={} seed={} max_depth={} background={} "
        "frame={} camera={};{}",
        desc.name, content_hash(desc.name), w, h, scene.render.spp, scene.render.seed,
        scene.render.max_depth, scene.render.transparent ? "transparent" : "visible",
        frame, ray_text(scene.camera.generate_ray(0, 0)),
        ray_text(scene.camera.generate_ray(float(w), float(h))));
}

HalfRenderHeader half_render_header(const SceneDesc& desc, const Scene& scene, int frame,
                                    const SampleSums& sums)
{
    HalfRenderHeader header;
    header.render_key = render_key(desc, scene, frame);
    header.width      = sums.width;
    header.height     = sums.height;
    header.spp        = scene.render.spp;
    header.half       = sums.halves;
    return header;
}

bool read_half_renders(const std::string& even_path, const std::string& odd_path,
                       const std::string& key, SampleSums& sums, std::string& error)
{
    HalfRenderHeader halves[2];
    const std::string* paths[2] = {&even_path, &odd_path};
    for (int k = 0; k < 2; ++k) {
        HalfRenderHeader& h = halves[k];
        if (!read_half_header(*paths[k], h, error)) return false;
        if (h.half != SampleSums::Halves(k)) {
            error = Strutil::fmt::format(
                "--join-halves: '{}' is half {}, but it is given as half {}: give the "
                "--sample-half a render first, then the b render",
                *paths[k], half_name(h.half), half_name(SampleSums::Halves(k)));
            return false;
        }
        if (h.render_key != key) {
            error = Strutil::fmt::format(
                "--join-halves: '{}' is a half of another image than this join makes "
                "({}): render both halves and join them with the same scene and options",
                *paths[k], key_difference(h.render_key, key));
            return false;
        }
    }
    sums.width             = halves[0].width;
    sums.height            = halves[0].height;
    sums.halves            = SampleSums::kBoth;
    sums.samples_per_pixel = halves[0].spp;
    sums.pixels.assign(size_t(sums.width) * sums.height, PixelSums(0));
    for (int k = 0; k < 2; ++k) {
        if (!read_half_sums(*paths[k], halves[k], sums, error)) return false;
        const int expected =
            k == 0 ? (sums.samples_per_pixel + 1) / 2 : sums.samples_per_pixel / 2;
        if (!sums.pixels.empty() && sums.pixels[0].half[k].samples != expected) {
            error =
                Strutil::fmt::format("--join-halves: '{}' holds {} samples a pixel, "
                                     "not the {} of half {} of a {} spp render",
                                     *paths[k], sums.pixels[0].half[k].samples, expected,
                                     half_name(halves[k].half), sums.samples_per_pixel);
            return false;
        }
    }
    return true;
}

} // namespace gk
