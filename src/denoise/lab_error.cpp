// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/lab_error.h"

#include <cmath>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include "denoise/layer_lookup.h"

namespace gk {

using namespace OIIO;
using Strutil::fmt::format;

namespace {

// The chosen layer of `image` over `roi` as interleaved Lab.
bool image_lab(const ImageBuf& image, ROI roi, const LabErrorParams& params,
               std::vector<float>& lab, std::string& error)
{
    std::vector<int> channels;
    std::string space, xyz_space;
    std::string label = image.name().empty() ? "image" : format("'{}'", image.name());
    if (!find_layer(image.spec(), params.layer, {"R", "G", "B"}, "layer", channels,
                    error)) {
        error = label + " " + error;
        return false;
    }
    if (!params.color->image_colorspace(
            params.colorspace, image.spec().get_string_attribute("oiio:ColorSpace"),
            space, error) ||
        !params.color->xyz_colorspace(params.xyz, xyz_space, error))
        return false;
    lab = read_channels(image, roi, channels);
    return rgb_to_lab(*params.color, space, xyz_space, lab.data(), roi.width(),
                      roi.height(), error);
}

} // namespace

bool lab_error(ImageBuf& dst, const ImageBuf& a, const ImageBuf& b,
               const LabErrorParams& params, double& rms, ROI roi, int nthreads)
{
    if (!params.color) {
        dst.errorfmt("lab_error: no colour config given");
        return false;
    }
    if (a.roi().xbegin != b.roi().xbegin || a.roi().xend != b.roi().xend ||
        a.roi().ybegin != b.roi().ybegin || a.roi().yend != b.roi().yend) {
        dst.errorfmt(
            "images differ in size: {} and {}; compare images of the same data window",
            a.roi(), b.roi());
        return false;
    }
    if (!roi.defined()) roi = a.roi();
    std::string error;
    std::vector<float> lab_a, lab_b;
    if (!image_lab(a, roi, params, lab_a, error) ||
        !image_lab(b, roi, params, lab_b, error)) {
        dst.errorfmt("{}", error);
        return false;
    }
    ImageSpec spec(roi.width(), roi.height(), 1, TypeFloat);
    spec.x            = roi.xbegin;
    spec.y            = roi.ybegin;
    spec.full_x       = a.spec().full_x;
    spec.full_y       = a.spec().full_y;
    spec.full_width   = a.spec().full_width;
    spec.full_height  = a.spec().full_height;
    spec.channelnames = {"deltaE"};
    std::vector<float> delta(size_t(roi.npixels()));
    double sum = 0;
    for (size_t i = 0; i < delta.size(); ++i) {
        double d2 = 0;
        for (int c = 0; c < 3; ++c) {
            double d = double(lab_a[3 * i + c]) - lab_b[3 * i + c];
            d2 += d * d;
        }
        sum += d2;
        delta[i] = float(std::sqrt(d2));
    }
    rms = delta.empty() ? 0.0 : std::sqrt(sum / double(delta.size()));
    dst.reset(spec);
    dst.set_pixels(dst.roi(), TypeFloat, delta.data());
    return true;
}

} // namespace gk
