// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "spelling.h"

#include <algorithm>
#include <numeric>

namespace gk {

int edit_distance(std::string_view a, std::string_view b)
{
    std::vector<int> row(b.size() + 1);
    std::iota(row.begin(), row.end(), 0);
    for (size_t i = 1; i <= a.size(); ++i) {
        int diagonal = row[0];
        row[0]       = int(i);
        for (size_t j = 1; j <= b.size(); ++j) {
            int above = row[j];
            row[j]    = std::min(
                   {row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string closest_spelling(std::string_view word,
                             const std::vector<std::string>& candidates)
{
    // No name of ours is this long: a word of a gigabyte is no typo, and its
    // distances would take minutes.
    constexpr size_t kLongestTypo = 1024;
    if (word.size() > kLongestTypo) return {};
    std::string best;
    int best_distance = std::max<int>(2, int(word.size()) / 3) + 1;
    for (const std::string& c : candidates) {
        int d = edit_distance(word, c);
        if (d < best_distance) {
            best_distance = d;
            best          = c;
        }
    }
    return best;
}

std::string did_you_mean(std::string_view word,
                         const std::vector<std::string>& candidates)
{
    std::string best = closest_spelling(word, candidates);
    return best.empty() ? std::string() : "; did you mean '" + best + "'?";
}

} // namespace gk
