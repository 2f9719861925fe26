// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "scene.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <nlohmann/json.hpp>

#include "common/echo.h"
#include "common/frames.h"
#include "common/input_file.h"
#include "common/spelling.h"
#include "lights/directional_light.h"
#include "lights/environment_light.h"
#include "rng.h"

namespace gk {

using nlohmann::json;
using OIIO::Strutil::fmt::format;

namespace {

/// The largest scene file read: a shot's keys take kilobytes a frame; a
/// gigabyte of JSON took 37 s to parse before any message.
constexpr uintmax_t kLargestSceneFile = uintmax_t(64) << 20;

constexpr size_t kMostLights = 1024;

/// Paths in a scene file are relative to the file.
std::string relative_to_scene_file(const std::string& file, const std::string& path)
{
    const std::string dir = OIIO::Filesystem::parent_path(file);
    return OIIO::Filesystem::path_is_absolute(path) || dir.empty() ? path
                                                                   : dir + "/" + path;
}

/// Reads one JSON object and remembers which keys were read, so that every
/// key the file has but we never asked for is reported (Mitsuba's rule:
/// an unreferenced property is an error, not silently ignored). Use it
/// through read_object, which makes that check when the reading is done.

class ObjectReader {
public:
    ObjectReader(const json& object, std::string path, const std::string& file)
        : object_(object), path_(std::move(path)), file_(file)
    {
        if (!object_.is_object()) fail(path_, "must be a JSON object");
    }
    void reject_unread_keys() const
    {
        std::vector<std::string> known(read_.begin(), read_.end());
        for (auto it = object_.begin(); it != object_.end(); ++it)
            if (!read_.count(it.key()))
                fail(key_path(it.key()), "unknown key" + did_you_mean(it.key(), known));
    }

    bool has(const std::string& key)
    {
        read_.insert(key);
        return object_.contains(key);
    }
    const json& at(const std::string& key) { return object_.at(key); }
    std::string key_path(const std::string& key) const
    {
        return path_.empty() ? key : path_ + "." + key;
    }
    [[noreturn]] void fail(const std::string& key_path, const std::string& what) const
    {
        throw SceneError(format("{}: '{}': {}", file_, echoed(key_path), what));
    }

    template <typename T>
    void read(const std::string& key, T& value)
    {
        if (!has(key)) return;
        try {
            at(key).get_to(value);
        } catch (const json::exception&) {
            fail(key_path(key),
                 format("has the wrong type ({})", echoed(at(key).dump())));
        }
    }
    /// A whole number in [lo, hi]: get_to would truncate 31.9 to 31 and wrap
    /// -1 to 2^64 - 1.
    template <typename T>
    void read_integer(const std::string& key, T& value, long long lo, long long hi)
    {
        if (!has(key)) return;
        value = T(integer(at(key), key_path(key), lo, hi));
    }
    long long integer(const json& v, const std::string& path, long long lo,
                      long long hi) const
    {
        const bool too_big = v.is_number_unsigned() &&
                             v.get<unsigned long long>() > (unsigned long long)(hi);
        if (!v.is_number_integer() || too_big || v.get<long long>() < lo ||
            v.get<long long>() > hi)
            fail(path, format("must be a whole number in {}..{}, not {}", lo, hi,
                              echoed(v.dump())));
        return v.get<long long>();
    }
    void read_vec3(const std::string& key, Vec3& value)
    {
        if (!has(key)) return;
        const json& v = at(key);
        if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
            !v[2].is_number())
            fail(key_path(key),
                 format("must be an array of 3 numbers, not {}", echoed(v.dump())));
        value = Vec3(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
    }
    /// A colour may be written as one grey number or as [r, g, b].
    void read_rgb(const std::string& key, RGB& value)
    {
        if (has(key) && at(key).is_number())
            value = RGB(at(key).get<float>());
        else
            read_vec3(key, value);
    }

private:
    const json& object_;
    std::string path_;
    const std::string& file_;
    std::set<std::string> read_;
};

/// Runs `body` on a reader of `object`, then refuses the keys it left
/// unread. (A destructor would have to throw for that.)
template <typename Body>
auto read_object(const json& object, const std::string& path, const std::string& file,
                 Body&& body)
{
    ObjectReader r(object, path, file);
    if constexpr (std::is_void_v<decltype(body(r))>) {
        body(r);
        r.reject_unread_keys();
    } else {
        auto result = body(r);
        r.reject_unread_keys();
        return result;
    }
}

/// An array of keys, {"frame": F, ...} in increasing frames; `per_key` reads
/// the rest of each key (docs/scene-format.md, "Animation").
template <typename PerKey>
void read_keys(const json& keys, const std::string& path, const std::string& file,
               PerKey&& per_key)
{
    if (!keys.is_array() || keys.empty())
        throw SceneError(format("{}: '{}': must be a non-empty array of keys like "
                                "{{\"frame\": 1, ...}}",
                                file, path));
    double previous = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < keys.size(); ++k) {
        const std::string key_path = format("{}[{}]", path, k);
        read_object(keys[k], key_path, file, [&](ObjectReader& r) {
            if (!r.has("frame") || !r.at("frame").is_number())
                r.fail(key_path + ".frame", "is required: the frame number of the key");
            const double frame = r.at("frame").get<double>();
            if (!std::isfinite(frame) || frame <= previous)
                r.fail(key_path + ".frame",
                       format("{} must come after the frame of the key before it",
                              echoed(r.at("frame").dump())));
            previous = frame;
            per_key(r, frame);
        });
    }
}

struct TrsParts {
    Vec3 translate{0}, rotate{0}, scale{1};
};

/// "translate", "rotate" (degrees, XYZ Euler) and "scale" (a number or 3).
TrsParts read_trs(ObjectReader& r)
{
    TrsParts trs;
    r.read_vec3("translate", trs.translate);
    r.read_vec3("rotate", trs.rotate);
    if (r.has("scale") && r.at("scale").is_number())
        trs.scale = Vec3(r.at("scale").get<float>());
    else
        r.read_vec3("scale", trs.scale);
    return trs;
}

/// {"matrix": 4 rows of 4 numbers, last row 0 0 0 1}, or any of
/// "translate", "rotate" (degrees, XYZ Euler) and "scale" (a number or 3).
Affine read_transform(const json& j, const std::string& path, const std::string& file)
{
    return read_object(j, path, file, [&](ObjectReader& r) -> Affine {
        if (r.has("matrix")) {
            const json& rows = r.at("matrix");
            auto fail        = [&] {
                r.fail(
                           path + ".matrix",
                           format("must be 4 rows of 4 numbers with the last row [0, 0, 0, 1] "
                                         "(row-major, acting on column vectors), not {}",
                                  echoed(rows.dump())));
            };
            if (!rows.is_array() || rows.size() != 4) fail();
            Affine a;
            for (size_t row = 0; row < 4; ++row) {
                if (!rows[row].is_array() || rows[row].size() != 4) fail();
                for (size_t c = 0; c < 4; ++c) {
                    if (!rows[row][c].is_number()) fail();
                    const float v = rows[row][c].get<float>();
                    if (!std::isfinite(v)) fail();
                    if (row < 3)
                        a.m[row][c] = v;
                    else if (std::abs(v - (c == 3 ? 1.0f : 0.0f)) > 1e-6f)
                        fail();
                }
            }
            if (r.has("translate") || r.has("rotate") || r.has("scale"))
                r.fail(path,
                       "give either \"matrix\" or translate/rotate/scale, not both");
            return a;
        }
        const TrsParts trs = read_trs(r);
        return Affine::from_trs(trs.translate, trs.rotate, trs.scale);
    });
}

FovAxis read_fov_axis(ObjectReader& r)
{
    const std::vector<std::pair<std::string, FovAxis>> axes = {
        {"shorter", FovAxis::shorter},
        {"longer", FovAxis::longer},
        {"horizontal", FovAxis::horizontal},
        {"vertical", FovAxis::vertical}};
    std::string name = "shorter";
    r.read("fov_axis", name);
    std::vector<std::string> names;
    for (const auto& [n, axis] : axes) {
        if (n == name) return axis;
        names.push_back(n);
    }
    r.fail("camera.fov_axis",
           format("'{}' is not an axis ({}){}", echoed(name),
                  OIIO::Strutil::join(names, ", "), did_you_mean(name, names)));
}

/// A camera-to-world matrix (Blender's camera matrix_world): the camera
/// looks down its local -Z with +Y up. Scale in it is ignored.
void camera_from_matrix(const Affine& a, ObjectReader& r, const std::string& path,
                        CameraDesc& cam)
{
    const Vec3 back = a.column(2), up = a.column(1);
    if (back.length() == 0 || up.length() == 0 || (back % up).length() == 0)
        r.fail(path, "its Y and Z columns must be non-zero and not parallel");
    cam.position = a.translation();
    cam.target   = cam.position - back.normalized();
    cam.up       = up.normalized();
}

/// Where the camera is and what it sees: a matrix or position/target/up, and
/// the fov. Of the camera object, or of one of its keys.
void read_camera_pose(ObjectReader& r, const std::string& path, const std::string& file,
                      CameraDesc& cam)
{
    if (r.has("matrix")) {
        if (r.has("position") || r.has("target") || r.has("up"))
            r.fail(path + ".matrix",
                   "give either a matrix or position/target/up, not both");
        const json matrix = {{"matrix", r.at("matrix")}};
        camera_from_matrix(read_transform(matrix, path, file), r, path + ".matrix", cam);
    }
    r.read_vec3("position", cam.position);
    r.read_vec3("target", cam.target);
    r.read_vec3("up", cam.up);
    r.read("fov", cam.fov_degrees);
}

/// "keys": each key a pose; what a key leaves out is the camera's own.
void read_camera_keys(const json& j, const std::string& file, const CameraDesc& cam,
                      CameraKeys& keys)
{
    read_keys(j, "camera.keys", file, [&](ObjectReader& r, double frame) {
        CameraDesc pose = cam;
        read_camera_pose(r, format("camera.keys[{}]", keys.position.size()), file, pose);
        keys.position.add(frame, pose.position);
        keys.target.add(frame, pose.target);
        keys.up.add(frame, pose.up);
        keys.fov_degrees.add(frame, pose.fov_degrees);
    });
}

void read_camera(const json& j, const std::string& file, CameraDesc& cam,
                 CameraKeys& keys)
{
    read_object(j, "camera", file, [&](ObjectReader& r) {
        read_camera_pose(r, "camera", file, cam);
        cam.fov_axis = read_fov_axis(r);
        if (r.has("resolution")) {
            const json& res = r.at("resolution");
            if (!res.is_array() || res.size() != 2)
                r.fail("camera.resolution", "must be [width, height]");
            cam.width  = int(r.integer(res[0], "camera.resolution", 1, 65536));
            cam.height = int(r.integer(res[1], "camera.resolution", 1, 65536));
        }
        if (r.has("keys")) read_camera_keys(r.at("keys"), file, cam, keys);
    });
}

/// "keys": [{"frame": F, "translate": ..., "rotate": ..., "scale": ...}]:
/// each part interpolated apart, then composed as a still's.
TransformKeys read_transform_keys(const json& j, const std::string& path,
                                  const std::string& file)
{
    TransformKeys keys;
    read_keys(j, path, file, [&](ObjectReader& r, double frame) {
        if (r.has("matrix"))
            r.fail(path, "keys take translate/rotate/scale, which interpolate; a matrix "
                         "does not");
        const TrsParts trs = read_trs(r);
        keys.translate.add(frame, trs.translate);
        keys.rotate.add(frame, trs.rotate);
        keys.scale.add(frame, trs.scale);
    });
    return keys;
}

void read_medium(const json& j, const std::string& file, MediumDesc& m)
{
    read_object(j, "medium", file, [&](ObjectReader& r) {
        r.read("type", m.type);
        if (m.type != "vdb" && m.type != "homogeneous")
            r.fail("medium.type", format("'{}' is not a medium type (vdb, homogeneous)",
                                         echoed(m.type)));
        if (m.type == "vdb") {
            r.read("vdb", m.vdb_path);
            if (m.vdb_path.empty())
                r.fail("medium.vdb",
                       "is required: the OpenVDB file with the density grid");
            m.vdb_path = relative_to_scene_file(file, m.vdb_path);
            r.read("grid", m.grid);
            if (r.has("transform")) {
                const json& t = r.at("transform");
                if (t.is_object() && t.contains("keys")) {
                    read_object(t, "medium.transform", file, [&](ObjectReader& keyed) {
                        if (keyed.has("keys"))
                            m.transform_keys = read_transform_keys(
                                keyed.at("keys"), "medium.transform.keys", file);
                    });
                } else {
                    m.transform = read_transform(t, "medium.transform", file);
                }
            }
        } else {
            if (r.has("transform"))
                r.fail("medium.transform", "is for vdb media; give a homogeneous "
                                           "medium's bounds in world space");
            Vec3 lo = m.bounds.min, hi = m.bounds.max;
            if (r.has("bounds")) {
                const json& b = r.at("bounds");
                if (!b.is_array() || b.size() != 2)
                    r.fail("medium.bounds",
                           "must be [[xmin,ymin,zmin],[xmax,ymax,zmax]]");
                // Named: the reader keeps a reference to the object it reads.
                const json corners = {{"min", b[0]}, {"max", b[1]}};
                read_object(corners, "medium.bounds", file, [&](ObjectReader& lohi) {
                    lohi.read_vec3("min", lo);
                    lohi.read_vec3("max", hi);
                });
            }
            m.bounds = Box3(lo, hi);
            r.read("density", m.density);
        }
        r.read("density_scale", m.density_scale);
        r.read_rgb("albedo", m.albedo);
        r.read("g", m.g);
        r.read("surface_density", m.surface_density);
    });
}

/// A light's colour: finite and >= 0 (NaN passes `>= 0`, and an infinite
/// irradiance renders NaN pixels).
RGB read_light_colour(ObjectReader& r, const char* key, const RGB& fallback)
{
    RGB c = fallback;
    r.read_rgb(key, c);
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(c[i]) || c[i] < 0)
            r.fail(r.key_path(key),
                   format("({}, {}, {}) must be finite and >= 0", c.x, c.y, c.z));
    return c;
}

/// "direction": [x, y, z], or keys: "direction": [{"frame": 1, "value": [x,
/// y, z]}, ...] in increasing frames, no two consecutive ones opposite.
Keyframes<Vec3> read_light_directions(ObjectReader& r, const std::string& file)
{
    const std::string key_path = r.key_path("direction");
    auto checked               = [&](const Vec3& d) {
        if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z) ||
            d.length() == 0)
            r.fail(key_path, format("({}, {}, {}) must be finite and not the zero vector",
                                                  d.x, d.y, d.z));
        return d.normalized();
    };
    if (!r.has("direction") || !r.at("direction").is_array() ||
        r.at("direction").empty() || !r.at("direction")[0].is_object()) {
        Vec3 d(0, -1, 0);
        r.read_vec3("direction", d);
        return Keyframes<Vec3>(checked(d));
    }
    Keyframes<Vec3> keys;
    read_keys(r.at("direction"), key_path, file, [&](ObjectReader& key, double frame) {
        Vec3 d(0);
        key.read_vec3("value", d);
        d = checked(d);
        if (!keys.empty() && (keys.at(keys.last_frame()) + d).length() < 1e-3f)
            key.fail(key_path, "two consecutive keys point opposite ways: the direction "
                               "between them is undefined; add a key in between");
        keys.add(frame, d);
    });
    return keys;
}

std::shared_ptr<const Light> read_directional_light(ObjectReader& r,
                                                    const std::string& file)
{
    Keyframes<Vec3> directions = read_light_directions(r, file);
    const RGB irradiance       = read_light_colour(r, "irradiance", RGB(1));
    return std::make_shared<DirectionalLight>(std::move(directions), irradiance);
}

std::shared_ptr<const Light> read_environment_light(ObjectReader& r,
                                                    const std::string& file)
{
    const RGB radiance = read_light_colour(r, "radiance", RGB(1));
    std::string map;
    r.read("map", map);
    if (map.empty()) return std::make_shared<EnvironmentLight>(radiance);
    map = relative_to_scene_file(file, map);
    try {
        return std::make_shared<EnvironmentLight>(
            radiance, std::make_shared<EnvironmentMap>(EnvironmentMap::read(map)));
    } catch (const std::exception& e) {
        r.fail(r.key_path("map"),
               format("{} (\"map\" takes a lat-long image, e.g. an EXR)", e.what()));
    }
}

/// The parser entry of each light type.
using LightReader = std::shared_ptr<const Light> (*)(ObjectReader&, const std::string&);
const std::vector<std::pair<std::string, LightReader>>& light_readers()
{
    static const std::vector<std::pair<std::string, LightReader>> readers = {
        {"directional", read_directional_light},
        {"environment", read_environment_light},
    };
    return readers;
}

void read_lights(const json& j, const std::string& file, Lights& lights)
{
    if (!j.is_array())
        throw SceneError(format("{}: 'lights': must be an array of light objects", file));
    // Each light costs a shadow ray at every scattering event, and each sun
    // a transmittance field of the guides (about 2 MB).
    if (j.size() > kMostLights)
        throw SceneError(
            format("{}: 'lights' has {} lights; gkrender renders at most {}: "
                   "merge suns that shine one way, environments into one "
                   "(their radiances add), or bake many suns into an "
                   "environment map",
                   file, j.size(), kMostLights));
    lights.clear();
    std::vector<std::string> types;
    for (const auto& [type, reader] : light_readers())
        types.push_back(type);
    for (size_t i = 0; i < j.size(); ++i) {
        std::string path = format("lights[{}]", i);
        read_object(j[i], path, file, [&](ObjectReader& r) {
            std::string type;
            r.read("type", type);
            LightReader reader = nullptr;
            for (const auto& [name, read] : light_readers())
                if (name == type) reader = read;
            if (!reader)
                r.fail(path + ".type",
                       format("'{}' is not a light type ({}){}", echoed(type),
                              OIIO::Strutil::join(types, ", "),
                              did_you_mean(type, types)));
            lights.push_back(reader(r, file));
        });
    }
}

/// "pixel_filter": {"type": "gaussian", "width": 1.5}, as Cycles' Film panel.
void read_pixel_filter(const json& j, const std::string& file, PixelFilterDesc& filter)
{
    read_object(j, "render.pixel_filter", file, [&](ObjectReader& r) {
        std::string type = pixel_filter_name(filter.type);
        r.read("type", type);
        std::vector<std::string> names;
        bool known = false;
        for (PixelFilterType t : {PixelFilterType::box, PixelFilterType::gaussian,
                                  PixelFilterType::blackman_harris}) {
            names.push_back(pixel_filter_name(t));
            if (type == names.back()) {
                filter.type = t;
                known       = true;
            }
        }
        if (!known)
            r.fail("render.pixel_filter.type",
                   format("'{}' is not a pixel filter ({}){}", echoed(type),
                          OIIO::Strutil::join(names, ", "), did_you_mean(type, names)));
        r.read("width", filter.width);
        if (!(filter.width > 0 && filter.width <= 16))
            r.fail("render.pixel_filter.width",
                   format("{} must be in (0, 16] pixels", filter.width));
    });
}

void read_render(const json& j, const std::string& file, RenderSettings& s)
{
    read_object(j, "render", file, [&](ObjectReader& r) {
        r.read_integer("spp", s.spp, 1, 1 << 20);
        r.read_integer("max_depth", s.max_depth, 1, 1 << 20);
        r.read_integer("seed", s.seed, 0, std::numeric_limits<long long>::max());
        std::string background = s.transparent ? "transparent" : "visible";
        r.read("background", background);
        if (background != "visible" && background != "transparent")
            r.fail("render.background",
                   format("'{}' must be \"visible\" or \"transparent\"",
                          echoed(background)));
        s.transparent = background == "transparent";
        r.read("frames", s.frames);
        std::vector<int> frames;
        std::string error;
        if (!s.frames.empty() && !parse_frames(s.frames, frames, error))
            r.fail("render.frames", error);
        if (r.has("pixel_filter"))
            read_pixel_filter(r.at("pixel_filter"), file, s.pixel_filter);
    });
}

/// How deep a scene's objects and arrays may nest: a scene needs 5 levels,
/// and values are echoed in messages by recursion.
constexpr int kDeepestNesting = 64;

/// Builds the document as nlohmann's own parser does, and refuses a key
/// given twice in one object (the JSON standard leaves it open, and nlohmann
/// keeps the last silently) and nesting past kDeepestNesting (60000 levels of
/// '[' crashed the message that echoed them). A SAX handler, not a parser
/// callback: nlohmann 3.11's callback parser scans the enclosing array at
/// the end of every object, which took 6 s for a shot's 200k camera keys.
class CheckedDomBuilder {
public:
    using Dom = nlohmann::detail::json_sax_dom_parser<json>;

    CheckedDomBuilder(json& root, const std::string& path) : dom_(root), path_(path) {}

    bool null() { return dom_.null(); }
    bool boolean(bool v) { return dom_.boolean(v); }
    bool number_integer(json::number_integer_t v) { return dom_.number_integer(v); }
    bool number_unsigned(json::number_unsigned_t v) { return dom_.number_unsigned(v); }
    bool number_float(json::number_float_t v, const json::string_t& s)
    {
        return dom_.number_float(v, s);
    }
    bool string(json::string_t& v) { return dom_.string(v); }
    bool binary(json::binary_t& v) { return dom_.binary(v); }
    bool start_object(std::size_t n)
    {
        nest();
        keys_.emplace_back();
        return dom_.start_object(n);
    }
    bool key(json::string_t& k)
    {
        if (!keys_.back().insert(k).second)
            throw SceneError(format("{}: key '{}' is given twice in one object; keep one",
                                    path_, echoed(k)));
        return dom_.key(k);
    }
    bool end_object()
    {
        --depth_;
        keys_.pop_back();
        return dom_.end_object();
    }
    bool start_array(std::size_t n)
    {
        nest();
        return dom_.start_array(n);
    }
    bool end_array()
    {
        --depth_;
        return dom_.end_array();
    }
    template <class Exception>
    bool parse_error(std::size_t position, const std::string& token, const Exception& e)
    {
        return dom_.parse_error(position, token, e); // throws e
    }

private:
    void nest()
    {
        if (++depth_ > kDeepestNesting)
            throw SceneError(format("{}: objects and arrays nest more than {} deep; a "
                                    "scene needs a few levels (docs/scene-format.md)",
                                    path_, kDeepestNesting));
    }

    Dom dom_;
    const std::string& path_;
    std::vector<std::set<std::string>> keys_;
    int depth_ = 0;
};

json parse_json(const std::string& text, const std::string& path)
{
    try {
        json root;
        CheckedDomBuilder builder(root, path);
        json::sax_parse(text, &builder);
        return root;
    } catch (const json::parse_error& e) {
        // nlohmann reports a byte offset; users want the line.
        size_t upto = std::min<size_t>(e.byte, text.size());
        int line    = 1 + int(std::count(text.begin(), text.begin() + long(upto), '\n'));
        throw SceneError(format("{}:{}: invalid JSON: {}", path, line, echoed(e.what())));
    } catch (
        const json::exception& e) { // a number too large for a double, found by fuzzing
        throw SceneError(format("{}: invalid JSON: {}", path, echoed(e.what())));
    }
}

void require(bool ok, const std::string& what)
{
    if (!ok) throw SceneError(what);
}

/// `grid` with `transform` applied after its own index-to-world map. The
/// tree is shared; every lookup goes through that map, so rotations,
/// non-uniform scales and shears all render (distances stay world units).
openvdb::FloatGrid::Ptr placed_in_world(const openvdb::FloatGrid::Ptr& grid,
                                        const Affine& transform)
{
    if (transform.m == Affine().m) return grid;
    // OpenVDB's matrices act on row vectors: the transpose of ours.
    openvdb::math::Mat4d rowwise = openvdb::math::Mat4d::identity();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            rowwise(c, r) = transform.m[size_t(r)][size_t(c)];
    openvdb::math::Transform::Ptr placed = grid->transform().copy();
    placed->postMult(rowwise);
    auto copy = openvdb::gridPtrCast<openvdb::FloatGrid>(grid->copyGrid());
    copy->setTransform(placed);
    return copy;
}

} // namespace

SceneDesc load_scene_file(const std::string& path)
{
    if (OIIO::Filesystem::exists(path))
        if (const std::string why = not_a_regular_file(path); !why.empty())
            throw SceneError(
                format("cannot read scene file '{}': it {}", echoed(path), why));
    std::ifstream in(path);
    if (!in) throw SceneError(format("cannot open scene file '{}'", echoed(path)));
    // A scene is a description; voxels and texels live in the files it names.
    const uintmax_t bytes = OIIO::Filesystem::file_size(path);
    if (bytes > kLargestSceneFile)
        throw SceneError(format("scene file '{}' has {:.1f} MB; a scene file is at most "
                                "{} MB (voxels belong in a VDB, a sky in an image)",
                                echoed(path), double(bytes) / 1e6,
                                kLargestSceneFile >> 20));
    std::stringstream text;
    text << in.rdbuf();
    return parse_scene(text.str(), path);
}

SceneDesc parse_scene(const std::string& text, const std::string& path)
{
    json root = parse_json(text, path);
    SceneDesc desc;
    desc.name = path;
    read_object(root, "", path, [&](ObjectReader& r) {
        if (r.has("camera"))
            read_camera(r.at("camera"), path, desc.camera, desc.camera_keys);
        if (!r.has("medium")) r.fail("medium", "is required");
        read_medium(r.at("medium"), path, desc.medium);
        if (r.has("lights")) read_lights(r.at("lights"), path, desc.lights);
        if (r.has("render")) read_render(r.at("render"), path, desc.render);
    });
    validate_scene(desc);
    return desc;
}

/// Every number a scene holds is finite: NaN passes `>= 0` checks, and an
/// infinite irradiance renders NaN pixels.
void require_finite(const SceneDesc& d)
{
    const std::string& f = d.name;
    auto check           = [&](const char* key, const Vec3& v) {
        require(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z),
                          format("{}: '{}' ({}, {}, {}) must be finite", f, key, v.x, v.y, v.z));
    };
    auto check1 = [&](const char* key, float v) { check(key, Vec3(v, 0, 0)); };
    check("camera.position", d.camera.position);
    check("camera.target", d.camera.target);
    check("camera.up", d.camera.up);
    check1("camera.fov", d.camera.fov_degrees);
    check("medium.albedo", d.medium.albedo);
    check1("medium.g", d.medium.g);
    check1("medium.density_scale", d.medium.density_scale);
    check1("medium.density", d.medium.density);
    check1("medium.surface_density", d.medium.surface_density);
}

namespace {

/// The camera of `desc` at `frame`: its keys interpolated, `up` renormalised.
CameraDesc camera_at_frame(const SceneDesc& desc, double frame)
{
    CameraDesc c           = desc.camera;
    const CameraKeys& keys = desc.camera_keys;
    if (!keys.animated()) return c;
    c.position    = keys.position.at(frame);
    c.target      = keys.target.at(frame);
    c.up          = keys.up.at(frame);
    c.fov_degrees = keys.fov_degrees.at(frame);
    if (c.up.length() > 0) c.up = c.up.normalized();
    return c;
}

/// The medium's transform at `frame`: keyed, or the still's.
Affine medium_transform_at(const MediumDesc& m, double frame)
{
    return m.transform_keys.animated() ? m.transform_keys.at(frame) : m.transform;
}

void validate_camera(const CameraDesc& c, const std::string& f, const std::string& where)
{
    require(c.width >= 1 && c.height >= 1 && c.width <= 65536 && c.height <= 65536,
            format("{}: resolution {}x{} is out of range (1..65536 per axis)", f, c.width,
                   c.height));
    require(
        c.fov_degrees > 0 && c.fov_degrees < 180,
        format("{}: '{}.fov' {} must be in (0, 180) degrees", f, where, c.fov_degrees));
    require((c.target - c.position).length() > 0,
            format("{}: '{}': position and target coincide", f, where));
    require(((c.target - c.position) % c.up).length() > 0,
            format("{}: '{}.up' is parallel to the view direction", f, where));
    for (const Vec3& v : {c.position, c.target, c.up})
        require(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) &&
                    std::isfinite(c.fov_degrees),
                format("{}: '{}' has a value that is not finite", f, where));
}

} // namespace

void validate_scene(const SceneDesc& d)
{
    require_finite(d);
    const std::string& f = d.name;
    validate_camera(d.camera, f, "camera");
    const Keyframes<Vec3>& key_frames = d.camera_keys.position;
    for (size_t k = 0; k < key_frames.size(); ++k)
        validate_camera(camera_at_frame(d, key_frames.frame(k)), f,
                        format("camera.keys[{}]", k));
    const MediumDesc& m = d.medium;
    require(
        std::abs(m.transform.determinant()) > 1e-12f,
        format("{}: 'medium.transform' is singular (determinant {}): it would flatten "
               "the medium",
               f, m.transform.determinant()));
    const Keyframes<Vec3>& moves = m.transform_keys.translate;
    for (size_t k = 0; k < moves.size(); ++k)
        require(std::abs(m.transform_keys.at(moves.frame(k)).determinant()) > 1e-12f,
                format("{}: 'medium.transform.keys[{}]' is singular: it would flatten "
                       "the medium",
                       f, k));
    require(m.g > -1 && m.g < 1, format("{}: 'medium.g' {} must be in (-1, 1)", f, m.g));
    for (int i = 0; i < 3; ++i)
        require(
            m.albedo[i] >= 0 && m.albedo[i] <= 1,
            format("{}: 'medium.albedo' component {} must be in [0, 1]", f, m.albedo[i]));
    require(m.density_scale >= 0,
            format("{}: 'medium.density_scale' {} must be >= 0", f, m.density_scale));
    require(m.density >= 0, format("{}: 'medium.density' {} must be >= 0", f, m.density));
    if (m.type == "homogeneous")
        for (int a = 0; a < 3; ++a)
            require(m.bounds.min[a] < m.bounds.max[a],
                    format("{}: 'medium.bounds' has min {} >= max {} along {}: a "
                           "homogeneous medium needs a box of some thickness on every "
                           "axis",
                           f, m.bounds.min[a], m.bounds.max[a], "xyz"[a]));
    require(m.surface_density > 0,
            format("{}: 'medium.surface_density' {} must be > 0", f, m.surface_density));
    require(d.render.spp >= 1 && d.render.spp <= 1 << 20,
            format("{}: spp {} must be in 1..1048576", f, d.render.spp));
    require(d.render.max_depth >= 1,
            format("{}: max_depth {} must be >= 1", f, d.render.max_depth));
}

namespace {

/// The most optical depth across a medium's bounds that free-flight
/// sampling handles: beyond it steps fall below float precision at the
/// far side (docs/scene-format.md).
constexpr double kMaxOpticalDepth = 1e6;

/// Refuses a medium so dense that rendering it would not end.
void check_optical_depth(const SceneDesc& desc, float sigma_max, const Box3& bounds)
{
    const double depth = double(sigma_max) * (bounds.max - bounds.min).length();
    require(std::isfinite(depth) && depth <= kMaxOpticalDepth,
            format("{}: the medium is {:.3g} mean free paths across (density_scale {} x "
                   "maximum density {} x {} world units); at most {:g} render: lower "
                   "medium.density_scale",
                   desc.name, depth, desc.medium.density_scale,
                   sigma_max / std::max(desc.medium.density_scale, 1e-30f),
                   (bounds.max - bounds.min).length(), kMaxOpticalDepth));
}

} // namespace

Scene make_scene(const SceneDesc& desc)
{
    validate_scene(desc);
    const MediumDesc& m = desc.medium;
    auto build_medium   = [&]() -> Medium {
        if (m.type == "homogeneous") {
            check_optical_depth(desc, m.density * m.density_scale, m.bounds);
            return HomogeneousMedium(m.bounds, m.density * m.density_scale, m.albedo,
                                       m.g);
        }
        openvdb::FloatGrid::Ptr grid = m.grid_data;
        try {
            if (!grid) grid = read_density_grid(m.vdb_path, m.grid);
            std::shared_ptr<DensityGrid> density;
            try { // OpenVDB's "nearly singular matrix" names no file
                grid    = placed_in_world(grid, m.transform);
                density = std::make_shared<DensityGrid>(*grid);
            } catch (const std::exception& e) {
                throw SceneError(format(
                      "{}: {}", echoed(m.grid_data ? desc.name : m.vdb_path), e.what()));
            }
            check_optical_depth(desc, m.density_scale * density->max_density(),
                                  density->world_bounds());
            return GridMedium(density, m.density_scale, m.albedo, m.g, m.surface_density);
        } catch (const SceneError&) {
            throw;
        } catch (const std::exception& e) {
            throw SceneError(e.what());
        }
    };
    return Scene{desc.name,      PerspectiveCamera(desc.camera),
                 build_medium(), desc.lights,
                 desc.render,    {}};
}

Affine TransformKeys::at(double frame) const
{
    return Affine::from_trs(translate.at(frame), rotate.at(frame), scale.at(frame));
}

bool SceneDesc::animated() const
{
    bool keyed_light = false;
    for (const auto& light : lights)
        keyed_light |= light->keyed();
    return camera_keys.animated() || medium.transform_keys.animated() ||
           bool(grid_for_frame) ||
           substitute_frame(medium.vdb_path, 0) != medium.vdb_path || keyed_light;
}

SceneDesc scene_at_frame(const SceneDesc& desc, int frame)
{
    SceneDesc still   = desc;
    still.camera      = camera_at_frame(desc, frame);
    still.camera_keys = {};
    MediumDesc& m     = still.medium;
    m.transform       = medium_transform_at(desc.medium, frame);
    m.transform_keys  = {};
    if (desc.grid_for_frame) m.grid_data = desc.grid_for_frame(frame);
    still.grid_for_frame = nullptr;
    m.vdb_path           = substitute_frame(m.vdb_path, frame);
    for (auto& light : still.lights)
        light = light->at_frame(frame);
    return still;
}

Scene make_frame_scene(const SceneDesc& shot, int frame)
{
    Scene scene = make_scene(scene_at_frame(shot, frame));
    // Each frame its own random streams, from its number alone: a frame
    // rendered by itself is the same frame of the sequence, bit for bit.
    scene.render.seed    = mix_bits(shot.render.seed * 0x9e3779b97f4a7c15ULL +
                                    uint64_t(uint32_t(frame)) + 1);
    const Affine now_inv = medium_transform_at(shot.medium, frame).inverse();
    for (int step : {-1, 1}) {
        const CameraDesc camera = camera_at_frame(shot, frame + step);
        validate_camera(camera, shot.name, format("camera at frame {}", frame + step));
        scene.neighbours.push_back(
            {PerspectiveCamera(camera),
             medium_transform_at(shot.medium, frame + step) * now_inv});
    }
    return scene;
}

} // namespace gk
