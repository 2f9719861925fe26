// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// "Did you mean ...?" for misspelled commands, modifiers, keys and grids.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace gk {

/// Levenshtein distance (insert, delete, substitute all cost 1).
int edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word`, or "" when nothing is close enough to be a
/// plausible typo (distance more than a third of the word, at least 2).
std::string closest_spelling(std::string_view word,
                             const std::vector<std::string>& candidates);

/// "; did you mean 'x'?" or "" -- ready to append to an error message.
std::string did_you_mean(std::string_view word,
                         const std::vector<std::string>& candidates);

} // namespace gk
