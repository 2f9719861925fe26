// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/frames.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

namespace gk {

using namespace OIIO;

namespace {

// Blender's "####" (four digits) in oiiotool's spelling, "@@@@"; a lone '#'
// keeps oiiotool's meaning of four digits.
std::string blender_runs_as_at(const std::string& token)
{
    std::string out = token;
    for (size_t i = 0; i < out.size(); ++i) {
        if (out[i] != '#') continue;
        const size_t end = std::min(out.find_first_not_of('#', i), out.size());
        if (end - i >= 2) std::fill(out.begin() + long(i), out.begin() + long(end), '@');
        i = end - 1;
    }
    return out;
}

// The number of frames of a range description ("a", "a-b", "a-bxn", joined
// by commas), counted without expanding it; -1 if a part is not of that
// form or leaves int. OIIO's own parser accepts more ("--5555" is a range
// it would expand to 4 GB: found by fuzzing), so nothing else reaches it.
long long count_frames(const std::string& description)
{
    long long total = 0;
    for (const std::string& part : Strutil::splits(description, ",")) {
        long long first = 0, last = 0, step = 1;
        char dash = 0, x = 0, rest = 0;
        const int n       = std::sscanf(part.c_str(), "%lld%c%lld%c%lld%c", &first, &dash,
                                        &last, &x, &step, &rest);
        const bool single = n == 1, range = n == 3 && dash == '-',
                   stepped = n == 5 && dash == '-' && x == 'x' && step != 0;
        const long long lo = std::numeric_limits<int>::min(),
                        hi = std::numeric_limits<int>::max();
        if (!(single || range || stepped) || first < lo || first > hi || last < lo ||
            last > hi || step < lo || step > hi)
            return -1;
        total += single ? 1 : std::abs(last - first) / std::abs(step) + 1;
    }
    return total;
}

} // namespace

// OIIO's own parser, so a pattern means exactly what it means to oiiotool.
// Its result is a printf format: a '%' of the file name is doubled first, or
// "shot_%0$.#.exr" would be a format the fuzzer found undefined behaviour in.
bool frame_pattern(const std::string& token, std::string& pattern,
                   std::string& inline_frames)
{
    if (token.find_first_of("#@") == std::string::npos) return false;
    const std::string spelled =
        Strutil::replace(blender_runs_as_at(token), "%", "%%", true);
    return Filesystem::parse_pattern(spelled.c_str(), 0, pattern, inline_frames) &&
           pattern != spelled;
}

bool parse_frames(const std::string& description, std::vector<int>& frames,
                  std::string& error)
{
    frames.clear();
    const long long count = count_frames(description);
    if (count > kMaxFrames) {
        error = Strutil::fmt::format(
            "frame range '{}' has {} frames; one run takes at most {}: split the shot",
            description, count, kMaxFrames);
        return false;
    }
    if (count > 0 && Filesystem::enumerate_sequence(description, frames) &&
        !frames.empty())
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

} // namespace gk
