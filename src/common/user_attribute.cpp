// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "user_attribute.h"

#include <algorithm>
#include <iterator>

namespace gk {

bool check_user_attribute(const std::string& name, const std::string& value,
                          std::string& error)
{
    static const char* const kStructural[] = {"channels",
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
                                              "oiio:ColorSpace"};
    const bool taken                       = name.rfind("gkrender:", 0) == 0 ||
                       std::find(std::begin(kStructural), std::end(kStructural), name) !=
                           std::end(kStructural);
    if (name.empty() || taken || name.find_first_of("=\n") != std::string::npos) {
        error = "--attrib '" + name +
                "': name an attribute of your own (studio:job, say), not an OpenEXR or "
                "gkrender one, without '=' or a line break";
        return false;
    }
    if (value.find('\n') != std::string::npos) {
        error = "--attrib " + name + ": the value must be one line";
        return false;
    }
    return true;
}

} // namespace gk
