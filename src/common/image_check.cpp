// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/image_check.h"

#include <vector>

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

namespace gk {

using namespace OIIO;

bool check_image_file(const std::string& path, std::string& error)
{
    auto input = ImageInput::open(path);
    if (!input) {
        error = Strutil::fmt::format("it does not read back: {}", OIIO::geterror());
        return false;
    }
    if (Strutil::iequals(input->format_name(), "openexr")) return true;
    const ImageSpec& spec = input->spec();
    std::vector<unsigned char> pixels(spec.image_bytes());
    if (!input->read_image(0, 0, 0, spec.nchannels, spec.format, pixels.data())) {
        error = Strutil::fmt::format("it does not read back whole (a full disk?): {}",
                                     input->geterror());
        return false;
    }
    return true;
}

} // namespace gk
