// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A camera in OpenEXR's standard header attributes worldToCamera and
// worldToNDC (ImfStandardAttributes.h), which gkrender writes and production
// renderers write too. Reading them gives gkrender the camera of another
// renderer's frame (gkrender --camera-from), with no exporter. Not every
// renderer keeps OpenEXR's NDC (a Houdini Mantra header quoted in a public
// issue thread holds clip space, -1..1, w = -z): such a file is refused, not
// misread.
//
// The conventions are OpenEXR's (and RenderMan's). Matrices act on row
// vectors, p' = p * M, as Imath stores them. Camera space is left-handed:
// x right, y up, z the view direction. NDC is the image plane with (0, 0) at
// the top-left and (1, 1) at the bottom-right corner of the display window,
// after the homogeneous divide; its z is discarded.
#pragma once

#include <string>

#include <Imath/ImathMatrix.h>
#include <OpenImageIO/imageio.h>

#include "camera.h"

namespace gk {

struct ExrCameraMatrices {
    Imath::M44f world_to_camera;
    Imath::M44f world_to_ndc;
};

/// What gkrender writes into its outputs for the camera it rendered with.
ExrCameraMatrices exr_camera_matrices(const PerspectiveCamera& camera);

/// Adds both attributes to a header that OIIO writes.
void add_exr_camera(OIIO::ImageSpec& spec, const ExrCameraMatrices& matrices);

/// The pinhole camera of a header that has both attributes: pose, field of
/// view and the display window's resolution. Throws SceneError naming `file`
/// and the attribute where there is none, or where it describes what
/// PerspectiveCamera cannot be: an orthographic, shifted, skewed or mirrored
/// projection, or non-square pixels.
CameraDesc camera_from_exr_header(const OIIO::ImageSpec& spec, const std::string& file);

/// Opens `file` and reads its camera (camera_from_exr_header).
CameraDesc read_exr_camera(const std::string& file);

} // namespace gk
