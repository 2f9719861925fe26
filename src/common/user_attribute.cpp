// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "user_attribute.h"

#include <algorithm>
#include <iterator>

#include <OpenImageIO/strutil.h>

namespace gk {

bool check_user_attribute(const std::string& name, const std::string& value,
                          std::string& error)
{
    // OpenEXR's required and structural attributes, and those our writers
    // set themselves (the camera, the colour space), in any case.
    static const char* const kTaken[] = {"channels",
                                         "compression",
                                         "dataWindow",
                                         "displayWindow",
                                         "lineOrder",
                                         "pixelAspectRatio",
                                         "screenWindowCenter",
                                         "screenWindowWidth",
                                         "tiles",
                                         "type",
                                         "name",
                                         "version",
                                         "chunkCount",
                                         "worldToCamera",
                                         "worldToNDC",
                                         "worldToScreen",
                                         "Software",
                                         "oiio:ColorSpace"};
    const bool taken =
        OIIO::Strutil::istarts_with(name, "gkrender:") ||
        OIIO::Strutil::istarts_with(name, "oiio:") ||
        OIIO::Strutil::istarts_with(name, "openexr:") ||
        std::any_of(std::begin(kTaken), std::end(kTaken),
                    [&](const char* t) { return OIIO::Strutil::iequals(name, t); });
    constexpr size_t kLongestName = 255; // OpenEXR's limit with long names
    if (name.empty() || taken || name.size() > kLongestName ||
        name.find_first_of("=\n") != std::string::npos) {
        error = "--attrib '" + name +
                "': name an attribute of your own (studio:job, say), not an OpenEXR, "
                "OIIO or gkrender one, in at most 255 bytes without '=' or a line break";
        return false;
    }
    if (value.find('\n') != std::string::npos) {
        error = "--attrib " + name + ": the value must be one line";
        return false;
    }
    return true;
}

} // namespace gk
