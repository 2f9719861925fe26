// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "exr_camera.h"

#include <algorithm>
#include <cmath>

#include <OpenImageIO/strutil.h>

#include "common/input_file.h"
#include "scene.h"

namespace gk {

using Imath::M44d;
using Imath::V3d;
using OIIO::ImageSpec;
using OIIO::TypeDesc;
using OIIO::Strutil::fmt::format;

namespace {

constexpr const char* kWorldToCamera = "worldToCamera";
constexpr const char* kWorldToNdc    = "worldToNDC";
// Arnold writes worldToScreen instead of worldToNDC: screen space, x and y
// from -1 to 1 across the display window, y up (read off a real Arnold 7.5
// frame, Autodesk/arnold-usd's testsuite/test_1232: its worldToScreen gives
// the 23.67 degrees of its CameraFov attribute).
constexpr const char* kWorldToScreen = "worldToScreen";

/// Screen space (-1..1, y up) to NDC (0..1, y down), on row vectors.
const M44d kScreenToNdc(0.5, 0, 0, 0,  //
                        0, -0.5, 0, 0, //
                        0, 0, 1, 0,    //
                        0.5, 0.5, 0, 1);
constexpr double kDegreesPerRadian = 180 / 3.14159265358979323846;

/// Camera space to NDC for a centred pinhole, before the divide by w = z:
/// x_ndc = 1/2 + x / (2 z tan_w), y_ndc = 1/2 - y / (2 z tan_h); z_ndc = 1/z.
M44d camera_to_ndc(double tan_half_width, double tan_half_height)
{
    return M44d(0.5 / tan_half_width, 0, 0, 0,   //
                0, -0.5 / tan_half_height, 0, 0, //
                0.5, 0.5, 0, 1,                  //
                0, 0, 1, 0);
}

V3d to_double(const Vec3& v)
{
    return V3d(v.x, v.y, v.z);
}

/// A 4x4 matrix attribute, float or double in the file.
bool find_matrix(const ImageSpec& spec, const char* name, const std::string& file,
                 M44d& m)
{
    // Case-sensitive: OIIO names V-Ray's cameraTransform "worldtocamera".
    const OIIO::ParamValue* p = spec.find_attribute(name, OIIO::TypeUnknown, true);
    if (!p) return false;
    const TypeDesc type  = p->type();
    const bool is_float  = type == OIIO::TypeMatrix44,
               is_double = type == TypeDesc(TypeDesc::DOUBLE, TypeDesc::MATRIX44);
    if (!(is_float || is_double) || p->nvalues() != 1)
        throw SceneError(format("'{}': its '{}' attribute is a {}, not a 4x4 matrix",
                                file, name, type.c_str()));
    for (int i = 0; i < 16; ++i)
        m[i / 4][i % 4] = is_float ? double(static_cast<const float*>(p->data())[i])
                                   : static_cast<const double*>(p->data())[i];
    for (int i = 0; i < 16; ++i)
        if (!std::isfinite(m[i / 4][i % 4]))
            throw SceneError(
                format("'{}': its '{}' has a value that is not finite", file, name));
    return true;
}

/// The camera's pose from worldToCamera: rows of the 3x3 part act on
/// world points, so its columns are the camera's axes in world space.
struct Pose {
    V3d position, right, up, forward;
};

Pose pose_from_world_to_camera(const M44d& m, const std::string& file)
{
    auto fail = [&](const std::string& why) {
        throw SceneError(format("'{}': its {} {}; gkrender's camera is a rigid pinhole",
                                file, kWorldToCamera, why));
    };
    // To float rounding: a real Arnold 7.5 frame (arnold-usd's test_1232)
    // stores 0.99999988 for the 1.
    constexpr double kRounding = 1e-6;
    if (std::abs(m[0][3]) > kRounding || std::abs(m[1][3]) > kRounding ||
        std::abs(m[2][3]) > kRounding || std::abs(m[3][3] - 1) > kRounding)
        fail("has a projective last column (expected 0, 0, 0, 1)");
    const V3d axis[3]  = {V3d(m[0][0], m[1][0], m[2][0]), V3d(m[0][1], m[1][1], m[2][1]),
                          V3d(m[0][2], m[1][2], m[2][2])};
    const double scale = axis[0].length();
    // Uniform scale only changes camera-space units; shear or unequal scale
    // would be a camera that PerspectiveCamera cannot be.
    constexpr double kTolerance = 1e-4;
    for (int i = 0; i < 3; ++i) {
        if (!(std::abs(axis[i].length() - scale) <= kTolerance * scale))
            fail("scales its axes unequally");
        for (int j = i + 1; j < 3; ++j)
            if (std::abs(axis[i] ^ axis[j]) > kTolerance * scale * scale)
                fail("shears (its axes are not orthogonal)");
    }
    // OpenEXR's camera space is left-handed in a right-handed world.
    if ((axis[0] ^ (axis[1] % axis[2])) > 0)
        fail("is right-handed, so the image would be mirrored (OpenEXR's camera space "
             "is left-handed: x right, y up, z the view direction)");
    Pose pose;
    pose.right   = axis[0] / scale;
    pose.up      = axis[1] / scale;
    pose.forward = axis[2] / scale;
    pose.position =
        -(axis[0] * m[3][0] + axis[1] * m[3][1] + axis[2] * m[3][2]) / (scale * scale);
    return pose;
}

/// Where camera-space point (x, y, z), in world units, lands in NDC.
bool project_to_ndc(const Pose& pose, const M44d& world_to_ndc, const V3d& p, double& x,
                    double& y)
{
    const V3d w = pose.position + pose.right * p.x + pose.up * p.y + pose.forward * p.z;
    double h[4];
    for (int c = 0; c < 4; ++c)
        h[c] = w.x * world_to_ndc[0][c] + w.y * world_to_ndc[1][c] +
               w.z * world_to_ndc[2][c] + world_to_ndc[3][c];
    if (!(h[3] > 0)) return false;
    x = h[0] / h[3];
    y = h[1] / h[3];
    return true;
}

/// tan of half the field of view across the width and the height, after
/// checking that worldToNDC (made from the header's `projection`, which the
/// messages name) is a centred pinhole for this pose.
void field_of_view(const Pose& pose, const M44d& world_to_ndc, const char* projection,
                   int width, const std::string& file, double& tan_w, double& tan_h)
{
    auto fail = [&](const std::string& why) {
        throw SceneError(format("'{}': its {} {}; gkrender's camera is a centred pinhole "
                                "with square pixels",
                                file, projection, why));
    };
    // Far from the camera, relative to its distance from the origin, so that
    // float matrices with large translations keep their precision here.
    const double depth = 1 + pose.position.length();
    double x = 0, y = 0;
    if (!project_to_ndc(pose, world_to_ndc, V3d(depth, depth, depth), x, y))
        fail("puts points in front of the camera behind it");
    tan_w = 0.5 / (x - 0.5);
    tan_h = 0.5 / (0.5 - y);
    if (!(tan_w > 0 && tan_h > 0 && std::isfinite(tan_w) && std::isfinite(tan_h)))
        fail("flips or collapses the image");
    // The frame's corners at two depths must land on NDC's corners: this
    // refuses orthographic, shifted and skewed projections.
    // A twentieth of a pixel, plus what float matrices lose in a long lens
    // (their NDC scale is 1 / tan).
    const double tolerance = 0.05 / width + 1e-6 / std::min(tan_w, tan_h);
    for (double z : {depth, 3 * depth})
        for (double u : {-1.0, 1.0})
            for (double v : {-1.0, 1.0}) {
                const V3d p(u * tan_w * z, v * tan_h * z, z);
                if (!project_to_ndc(pose, world_to_ndc, p, x, y) ||
                    std::abs(x - 0.5 * (1 + u)) > tolerance ||
                    std::abs(y - 0.5 * (1 - v)) > tolerance)
                    fail("is not a centred perspective projection (orthographic, lens "
                         "shift or skew)");
            }
}

} // namespace

ExrCameraMatrices exr_camera_matrices(const PerspectiveCamera& camera)
{
    const V3d r = to_double(camera.right()), u = to_double(camera.up()),
              f = to_double(camera.forward()), p = to_double(camera.position());
    const M44d world_to_camera(r.x, u.x, f.x, 0, //
                               r.y, u.y, f.y, 0, //
                               r.z, u.z, f.z, 0, //
                               -(p ^ r), -(p ^ u), -(p ^ f), 1);
    const M44d world_to_ndc = world_to_camera * camera_to_ndc(camera.tan_half_width(),
                                                              camera.tan_half_height());
    return {Imath::M44f(world_to_camera), Imath::M44f(world_to_ndc)};
}

void add_exr_camera(ImageSpec& spec, const ExrCameraMatrices& matrices)
{
    spec.attribute(kWorldToCamera, OIIO::TypeMatrix44, &matrices.world_to_camera[0][0]);
    spec.attribute(kWorldToNdc, OIIO::TypeMatrix44, &matrices.world_to_ndc[0][0]);
}

CameraDesc camera_from_exr_header(const ImageSpec& spec, const std::string& file)
{
    M44d world_to_camera, world_to_ndc, world_to_screen;
    const bool has_ndc = find_matrix(spec, kWorldToNdc, file, world_to_ndc);
    const bool has_screen =
        !has_ndc && find_matrix(spec, kWorldToScreen, file, world_to_screen);
    if (has_screen) world_to_ndc = world_to_screen * kScreenToNdc;
    const char* missing = !find_matrix(spec, kWorldToCamera, file, world_to_camera)
                              ? kWorldToCamera
                          : !(has_ndc || has_screen) ? kWorldToNdc
                                                     : nullptr;
    if (missing)
        throw SceneError(format(
            "'{}' has no {} in its header, so it carries no camera: gkrender reads "
            "OpenEXR's standard {} and {} (or Arnold's {}), which gkrender writes. "
            "Blender writes none: export its camera with scripts/blender/export_scene.py",
            file, missing, kWorldToCamera, kWorldToNdc, kWorldToScreen));
    const int width = spec.full_width, height = spec.full_height;
    if (spec.x != spec.full_x || spec.y != spec.full_y || spec.width != width ||
        spec.height != height)
        throw SceneError(
            format("'{}': its data window ({}x{} at {},{}) is not its display "
                   "window ({}x{}): crop or extend it to the display window "
                   "first (oiiotool --croptofull)",
                   file, spec.width, spec.height, spec.x, spec.y, width, height));
    const float aspect = spec.get_float_attribute("PixelAspectRatio", 1.0f);
    if (std::abs(aspect - 1.0f) > 1e-4f)
        throw SceneError(format("'{}': its pixels are not square (PixelAspectRatio {}); "
                                "gkrender renders square pixels",
                                file, aspect));
    const Pose pose = pose_from_world_to_camera(world_to_camera, file);
    double tan_w = 0, tan_h = 0;
    const char* projection = has_ndc ? kWorldToNdc : kWorldToScreen;
    field_of_view(pose, world_to_ndc, projection, width, file, tan_w, tan_h);
    if (std::abs(tan_w * height / (tan_h * width) - 1) > 1e-3)
        throw SceneError(format("'{}': its {} has a field of view of {}:{} for an image "
                                "of {}x{} pixels, so its pixels are not square",
                                file, projection, tan_w, tan_h, width, height));
    CameraDesc camera;
    auto vec3 = [](const V3d& v) { return Vec3(float(v.x), float(v.y), float(v.z)); };
    camera.position = vec3(pose.position);
    // A target as far away as the camera is from the origin keeps the view
    // direction's float precision when the two are subtracted again.
    camera.target = vec3(pose.position + pose.forward * (1 + pose.position.length()));
    camera.up     = vec3(pose.up);
    camera.fov_degrees = float(2 * std::atan(tan_w) * kDegreesPerRadian);
    camera.fov_axis    = FovAxis::horizontal;
    camera.width       = width;
    camera.height      = height;
    return camera;
}

CameraDesc read_exr_camera(const std::string& file)
{
    if (const std::string why = not_a_regular_file(file); !why.empty())
        throw SceneError(format("--camera-from: cannot read '{}': it {}", file, why));
    auto in = OIIO::ImageInput::open(file);
    if (!in)
        throw SceneError(
            format("--camera-from: cannot read '{}': {}", file, OIIO::geterror()));
    return camera_from_exr_header(in->spec(), file);
}

} // namespace gk
