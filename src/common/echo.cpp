// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "echo.h"

#include <OpenImageIO/strutil.h>

namespace gk {

std::string echoed(std::string_view text, size_t most)
{
    if (text.size() <= most) return std::string(text);
    size_t cut = most;
    // Back off over UTF-8 continuation bytes (top bits 10).
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80)
        --cut;
    return OIIO::Strutil::fmt::format("{}... ({} bytes in all)", text.substr(0, cut),
                                      text.size());
}

} // namespace gk
