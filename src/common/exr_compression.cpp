// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/exr_compression.h"

#include <vector>

#include <OpenImageIO/strutil.h>

#include "common/spelling.h"

namespace gk {

bool check_exr_compression(const std::string& name, std::string& error)
{
    static const std::vector<std::string> kNames = {
        "none", "rle", "zip", "zips", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"};
    const size_t colon      = name.find(':');
    const std::string base  = name.substr(0, colon);
    const std::string level = colon == std::string::npos ? "" : name.substr(colon + 1);
    const bool known = std::find(kNames.begin(), kNames.end(), base) != kNames.end();
    if (known && (colon == std::string::npos || OIIO::Strutil::string_is_int(level)))
        return true;
    error = known ? "compression '" + name + "' has a level that is not an integer"
                  : "'" + name + "' is not an EXR compression" +
                        did_you_mean(base, kNames) + " (" +
                        OIIO::Strutil::join(kNames, ", ") + ")";
    return false;
}

} // namespace gk
