// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A camera in OpenEXR's worldToCamera and worldToNDC: what gkrender writes
// projects as its camera does, by OpenEXR's definitions, and what it reads
// back (or from a matrix written by hand) is the same camera.
#include <catch2/catch.hpp>

#include <OpenImageIO/imageio.h>

#include "render/exr_camera.h"
#include "render/rng.h"
#include "render/scene.h"

using namespace gk;
using Imath::M44f;
using Imath::V3f;

namespace {

CameraDesc camera(Vec3 position, Vec3 target, Vec3 up, float fov, FovAxis axis, int w,
                  int h)
{
    CameraDesc c;
    c.position    = position;
    c.target      = target;
    c.up          = up;
    c.fov_degrees = fov;
    c.fov_axis    = axis;
    c.width       = w;
    c.height      = h;
    return c;
}

/// Cameras off the origin, tilted, wide and long, far from the origin.
std::vector<CameraDesc> test_cameras()
{
    return {camera({0, 0.3f, 3.2f}, {0, 0, 0}, {0, 1, 0}, 40, FovAxis::shorter, 400, 300),
            camera({2, -1, 0.5f}, {-0.3f, 0.2f, 0.1f}, {0.2f, 0.1f, 1}, 75,
                   FovAxis::longer, 160, 320),
            camera({120, 40, -300}, {100, 35, -280}, {0, 1, 0}, 12, FovAxis::vertical,
                   1920, 800)};
}

OIIO::ImageSpec spec_with_camera(const CameraDesc& c)
{
    OIIO::ImageSpec spec(c.width, c.height, 3, OIIO::TypeFloat);
    add_exr_camera(spec, exr_camera_matrices(PerspectiveCamera(c)));
    return spec;
}

std::string refusal(const OIIO::ImageSpec& spec)
{
    try {
        camera_from_exr_header(spec, "render.exr");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

void set_matrix(OIIO::ImageSpec& spec, const char* name, const M44f& m)
{
    spec.attribute(name, OIIO::TypeMatrix44, &m[0][0]);
}

} // namespace

TEST_CASE("worldToNDC and worldToCamera project as gkrender's camera does")
{
    for (const CameraDesc& desc : test_cameras()) {
        const PerspectiveCamera cam(desc);
        const ExrCameraMatrices m = exr_camera_matrices(cam);
        Rng rng(7, 1);
        for (int i = 0; i < 200; ++i) {
            // A point through a random pixel, at a random distance.
            const float rx = rng.uniform() * desc.width, ry = rng.uniform() * desc.height;
            const Ray ray = cam.generate_ray(rx, ry);
            const Vec3 p  = ray.at(5 + 20 * rng.uniform());
            float x = 0, y = 0;
            REQUIRE(cam.project(p, x, y));
            // OpenEXR: p * worldToNDC, divided by w, is NDC; (0,0) top-left.
            V3f ndc;
            m.world_to_ndc.multVecMatrix(p, ndc);
            // A twentieth of a pixel: m44f's precision at 300 units from
            // the origin, where a wrong convention would be pixels off.
            CHECK(ndc.x * desc.width == Approx(x).margin(0.05));
            CHECK(ndc.y * desc.height == Approx(y).margin(0.05));
            // Camera space: z the distance along the view, x right, y up.
            V3f c;
            m.world_to_camera.multVecMatrix(p, c);
            const Vec3 d = p - desc.position;
            CHECK(c.z == Approx(d ^ cam.forward()).margin(1e-3));
            CHECK(c.z > 0);
            if (std::abs(x - 0.5f * desc.width) > 1)
                CHECK((c.x > 0) == (x > 0.5f * desc.width));
            if (std::abs(y - 0.5f * desc.height) > 1)
                CHECK((c.y > 0) == (y < 0.5f * desc.height));
        }
    }
}

TEST_CASE("a camera read from worldToCamera and worldToNDC is the camera written")
{
    for (const CameraDesc& desc : test_cameras()) {
        const CameraDesc back = camera_from_exr_header(spec_with_camera(desc), "x.exr");
        REQUIRE(back.width == desc.width);
        REQUIRE(back.height == desc.height);
        const PerspectiveCamera a(desc), b(back);
        for (float fx : {0.0f, 0.3f, 0.5f, 1.0f})
            for (float fy : {0.0f, 0.7f, 1.0f}) {
                const Ray ra = a.generate_ray(fx * desc.width, fy * desc.height);
                const Ray rb = b.generate_ray(fx * desc.width, fy * desc.height);
                CHECK((ra.direction - rb.direction).length() < 2e-5f);
                CHECK((ra.origin - rb.origin).length() <
                      1e-5f * (1 + ra.origin.length()));
            }
    }
}

TEST_CASE("a camera survives a real EXR file, and double matrices are read")
{
    const CameraDesc desc  = test_cameras()[1];
    const std::string path = "exr_camera_test.exr";
    OIIO::ImageSpec spec   = spec_with_camera(desc);
    std::vector<float> pixels(size_t(desc.width) * desc.height * 3, 0.5f);
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, spec));
    REQUIRE(out->write_image(OIIO::TypeFloat, pixels.data()));
    REQUIRE(out->close());
    const CameraDesc from_file = read_exr_camera(path);
    const CameraDesc from_spec = camera_from_exr_header(spec, path);
    CHECK(from_file.position == from_spec.position);
    CHECK(from_file.target == from_spec.target);
    CHECK(from_file.fov_degrees == from_spec.fov_degrees);

    // OIIO reads V-Ray's cameraTransform, a camera-to-world matrix, as
    // "worldtocamera": it is not OpenEXR's worldToCamera.
    OIIO::ImageSpec vray(desc.width, desc.height, 3, OIIO::TypeFloat);
    set_matrix(vray, "worldtocamera",
               M44f(2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1));
    set_matrix(vray, "worldToNDC",
               exr_camera_matrices(PerspectiveCamera(desc)).world_to_ndc);
    CHECK_THAT(refusal(vray), Catch::Contains("has no worldToCamera"));

    // Some writers store m44d: the same camera.
    const ExrCameraMatrices m = exr_camera_matrices(PerspectiveCamera(desc));
    OIIO::ImageSpec doubles(desc.width, desc.height, 3, OIIO::TypeFloat);
    for (auto [name, matrix] : {std::pair{"worldToCamera", &m.world_to_camera},
                                std::pair{"worldToNDC", &m.world_to_ndc}}) {
        const Imath::M44d d(*matrix);
        doubles.attribute(
            name, OIIO::TypeDesc(OIIO::TypeDesc::DOUBLE, OIIO::TypeDesc::MATRIX44),
            &d[0][0]);
    }
    const CameraDesc from_doubles = camera_from_exr_header(doubles, path);
    CHECK((from_doubles.position - from_spec.position).length() < 1e-5f);
    CHECK(from_doubles.fov_degrees == Approx(from_spec.fov_degrees).epsilon(1e-6));
}

TEST_CASE("a camera written by hand from OpenEXR's definitions is read as meant")
{
    // At (0, 0, 5) looking down world -z, y up: camera space is (x, y, 5 - z).
    // 90 degrees across a 200x100 image: tan_w = 1, tan_h = 1/2, so
    // x_ndc = 1/2 + x / 2z and y_ndc = 1/2 - y / z.
    const M44f world_to_camera(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 5, 1);
    const M44f camera_to_ndc(0.5f, 0, 0, 0, 0, -1, 0, 0, 0.5f, 0.5f, 0, 1, 0, 0, 1, 0);
    OIIO::ImageSpec spec(200, 100, 3, OIIO::TypeFloat);
    set_matrix(spec, "worldToCamera", world_to_camera);
    set_matrix(spec, "worldToNDC", world_to_camera * camera_to_ndc);
    const CameraDesc desc = camera_from_exr_header(spec, "hand.exr");
    const PerspectiveCamera cam(desc);
    CHECK((desc.position - Vec3(0, 0, 5)).length() < 1e-6f);
    auto direction = [&](float x, float y) { return cam.generate_ray(x, y).direction; };
    CHECK((direction(100, 50) - Vec3(0, 0, -1)).length() < 1e-6f);
    CHECK((direction(200, 50) - Vec3(1, 0, -1).normalized()).length() < 1e-6f);
    CHECK((direction(100, 0) - Vec3(0, 0.5f, -1).normalized()).length() < 1e-6f);
    CHECK((direction(0, 100) - Vec3(-1, -0.5f, -1).normalized()).length() < 1e-6f);
}

TEST_CASE("a camera gkrender cannot be is refused, naming the file and the attribute")
{
    const CameraDesc desc     = test_cameras()[0];
    const ExrCameraMatrices m = exr_camera_matrices(PerspectiveCamera(desc));
    auto with                 = [&](const M44f& to_camera, const M44f& to_ndc) {
        OIIO::ImageSpec spec(desc.width, desc.height, 3, OIIO::TypeFloat);
        set_matrix(spec, "worldToCamera", to_camera);
        set_matrix(spec, "worldToNDC", to_ndc);
        return spec;
    };
    OIIO::ImageSpec none(desc.width, desc.height, 3, OIIO::TypeFloat);
    CHECK_THAT(refusal(none), Catch::Contains("'render.exr' has no worldToCamera") &&
                                  Catch::Contains("export_scene.py"));
    set_matrix(none, "worldToCamera", m.world_to_camera);
    CHECK_THAT(refusal(none), Catch::Contains("has no worldToNDC"));

    // Mirrored: x negated in camera space and in NDC alike.
    const M44f flip_x(-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
    const M44f mirrored = m.world_to_camera * flip_x;
    CHECK_THAT(refusal(with(mirrored, m.world_to_ndc)), Catch::Contains("mirrored"));
    // Lens shift: NDC moved a tenth of the frame.
    M44f shifted = m.world_to_ndc;
    for (int r = 0; r < 4; ++r)
        shifted[r][0] += 0.1f * shifted[r][3];
    CHECK_THAT(refusal(with(m.world_to_camera, shifted)),
               Catch::Contains("worldToNDC is not a centred perspective"));
    // Orthographic: no divide by depth.
    const M44f ortho(0.25f, 0, 0, 0, 0, -0.25f, 0, 0, 0, 0, 1, 0, 0.5f, 0.5f, 0, 1);
    CHECK_THAT(refusal(with(m.world_to_camera, m.world_to_camera * ortho)),
               Catch::Contains("not a centred perspective"));
    // Stretched: the width's field of view twice the height's for a 4:3 image.
    const M44f stretch(0.5f, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.25f, 0, 0, 1);
    CHECK_THAT(refusal(with(m.world_to_camera, m.world_to_ndc * stretch)),
               Catch::Contains("pixels are not square"));
    // Sheared camera axes.
    M44f sheared = m.world_to_camera;
    sheared[0][1] += 0.2f;
    CHECK_THAT(refusal(with(sheared, m.world_to_ndc)), Catch::Contains("shears"));
    // A crop: the data window is not the display window.
    OIIO::ImageSpec crop = with(m.world_to_camera, m.world_to_ndc);
    crop.full_width += 10;
    CHECK_THAT(refusal(crop), Catch::Contains("is not its display window"));
    // Not a matrix.
    OIIO::ImageSpec text = with(m.world_to_camera, m.world_to_ndc);
    text.attribute("worldToNDC", "identity");
    CHECK_THAT(refusal(text), Catch::Contains("'worldToNDC' attribute is a string"));
}

TEST_CASE("Arnold's worldToScreen gives the camera of a real Arnold frame")
{
    // The header of Autodesk/arnold-usd's testsuite/test_1232/ref/reference.exr
    // (Arnold 7.5, 160x120): worldToCamera (whose 1 is stored as 0.99999988)
    // and worldToScreen as it stores them, to the digits oiiotool prints, and
    // no worldToNDC. Its CameraFov attribute says 23.6702 degrees across the
    // width.
    const M44f world_to_camera(0.837126f, 0.171978f, 0.519273f, 0, -4.47035e-08f,
                               0.949292f, -0.314395f, 0, 0.54701f, -0.263189f, -0.794677f,
                               0, 0.399172f, 0.382752f, 11.2262f, 0.99999988f);
    const M44f world_to_screen(3.99487f, 1.09427f, 0.519336f, 0.519273f, -2.13331e-07f,
                               6.04019f, -0.314434f, -0.314395f, 2.61041f, -1.67463f,
                               -0.794774f, -0.794677f, 1.9049f, 2.43539f, 7.76107f,
                               11.2262f);
    OIIO::ImageSpec spec(160, 120, 4, OIIO::TypeFloat);
    set_matrix(spec, "worldToCamera", world_to_camera);
    set_matrix(spec, "worldToScreen", world_to_screen);
    const CameraDesc desc = camera_from_exr_header(spec, "arnold.exr");
    CHECK(desc.fov_degrees == Approx(23.6702).epsilon(1e-4));
    CHECK(desc.width == 160);
    CHECK(desc.height == 120);
    // The camera looks down its +z: the third column of worldToCamera, read
    // as a world direction, is the view direction.
    const PerspectiveCamera cam(desc);
    const Vec3 forward = cam.generate_ray(80, 60).direction;
    CHECK((forward - Vec3(0.519273f, -0.314395f, -0.794677f).normalized()).length() <
          1e-4f);
    // Screen y is up: the top row of the image sees up the camera's y axis.
    const Vec3 up(0.171978f, 0.949292f, -0.263189f);
    CHECK(cam.generate_ray(80, 0).direction.dot(up) > 0);
}
