// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Frame sequences, the oiiotool way: '#' (four digits) and '@' (one digit
// each) wildcards, inline ranges ("shot.1-10#.exr") and --frames; and
// Blender's way: a run of two or more '#' is one digit each ("####" is four).
#pragma once

#include <string>
#include <vector>

namespace gk {

/// If `token` holds a frame wildcard, its printf form ("shot.%04d.exr") in
/// `pattern`, any inline frame range in `inline_frames`, and true.
bool frame_pattern(const std::string& token, std::string& pattern,
                   std::string& inline_frames);

/// The most frames one run takes: a range is expanded up front.
constexpr long long kMaxFrames = 1000000;

/// The frame numbers of a range description ("1-10", "1-10x2", "3,5,7"),
/// refusing one of more than kMaxFrames.
bool parse_frames(const std::string& description, std::vector<int>& frames,
                  std::string& error);

/// `token` with its wildcard replaced by `frame`, or `token` unchanged.
std::string substitute_frame(const std::string& token, int frame);

} // namespace gk
