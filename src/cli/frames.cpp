#include "cli/frames.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

namespace gk::cli {

using namespace OIIO;

// OIIO's own parser, so a pattern means exactly what it means to oiiotool.
bool frame_pattern(const std::string& token, std::string& pattern,
                   std::string& inline_frames)
{
    if (token.find_first_of("#@") == std::string::npos) return false;
    return Filesystem::parse_pattern(token.c_str(), 0, pattern, inline_frames) &&
           pattern != token;
}

bool parse_frames(const std::string& description, std::vector<int>& frames,
                  std::string& error)
{
    frames.clear();
    if (Filesystem::enumerate_sequence(description, frames) && !frames.empty())
        return true;
    error = Strutil::fmt::format("frame range '{}' is not like 1-10, 1-10x2 or 3,5,7",
                                 description);
    return false;
}

std::string substitute_frame(const std::string& token, int frame)
{
    std::string pattern, inline_frames;
    if (!frame_pattern(token, pattern, inline_frames)) return token;
    return Strutil::sprintf(pattern.c_str(), frame);
}

} // namespace gk::cli
