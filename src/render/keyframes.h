// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A value keyed over the frames of a shot: piecewise linear between keys,
// held before the first key and after the last (docs/scene-format.md,
// "Animation"). Linear keeps a motion AOV exact between keys; a smooth path
// is written as one key per frame.
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

namespace gk {

template <typename T>
class Keyframes {
public:
    Keyframes() = default;
    explicit Keyframes(const T& constant) { keys_.push_back({0.0, constant}); }

    /// Appends a key; frames must be given in increasing order (the scene
    /// reader checks).
    void add(double frame, const T& value) { keys_.push_back({frame, value}); }
    void clear() { keys_.clear(); }

    bool empty() const { return keys_.empty(); }
    bool animated() const { return keys_.size() > 1; }
    double last_frame() const { return keys_.back().first; }
    size_t size() const { return keys_.size(); }
    double frame(size_t k) const { return keys_[k].first; }

    /// The value at `frame`. Requires a key. A binary search: a shot's
    /// validation looks up every key, and 200k keys took minutes by a scan.
    T at(double frame) const
    {
        if (frame <= keys_.front().first) return keys_.front().second;
        // The first key after `frame`; the one before it is at or before.
        const auto next = std::upper_bound(
            keys_.begin() + 1, keys_.end(), frame,
            [](double f, const std::pair<double, T>& key) { return f < key.first; });
        if (next == keys_.end()) return keys_.back().second;
        const auto& [f0, v0] = *(next - 1);
        const auto& [f1, v1] = *next;
        const float t        = float((frame - f0) / (f1 - f0));
        return v0 + (v1 - v0) * t;
    }

private:
    std::vector<std::pair<double, T>> keys_;
};

} // namespace gk
