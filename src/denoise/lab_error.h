// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The paper's error metric (eq. 3): the RMS over pixels of the CIE L*a*b*
// distance between two images, and the per-pixel distance (Delta E 1976).
#pragma once

#include <string>

#include <OpenImageIO/imagebuf.h>

#include "denoise/color.h"

namespace gk {

struct LabErrorParams {
    const ColorContext* color = nullptr; // required
    std::string layer;      // "" = the beauty R,G,B; "indirect" = indirect.R,G,B
    std::string colorspace; // "" = each file's oiio:ColorSpace, else scene_linear
    std::string xyz;        // used only if the config lacks cie_xyz_d65_interchange
};

/// Writes into `dst` a one-channel float image "deltaE" with the Lab distance
/// of each pixel of `a` and `b` (same data window), and the RMS of it into
/// `rms`. Returns false with dst's error set on failure.
bool lab_error(OIIO::ImageBuf& dst, const OIIO::ImageBuf& a, const OIIO::ImageBuf& b,
               const LabErrorParams& params, double& rms, OIIO::ROI roi = {},
               int nthreads = 0);

} // namespace gk
