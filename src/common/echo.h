// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A user's string as it goes into a message. A scene key, a grid name or a
// value of a gigabyte must not become a gigabyte of error message.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace gk {

/// The longest user string a message quotes whole.
constexpr size_t kMostEchoed = 256;

/// `text` when it has at most `most` bytes; else its first `most` bytes (cut
/// at a UTF-8 character boundary), "..." and how long it was.
std::string echoed(std::string_view text, size_t most = kMostEchoed);

} // namespace gk
