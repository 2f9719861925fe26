// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A terminal progress bar with ETA. Silent when stderr is not a terminal so
// farm logs are not filled with carriage returns.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace gk {

class ProgressBar {
public:
    /// `enabled` is ANDed with isatty(stderr).
    ProgressBar(std::string label, long long total_work, bool enabled = true);
    ~ProgressBar();

    /// Thread-safe; redraws at most ten times a second.
    void advance(long long work_done = 1);
    void finish();
    /// Ends the bar where the work stopped short of its total.
    void stop();

private:
    void draw(long long done);

    std::string label_;
    long long total_;
    bool enabled_;
    std::atomic<long long> done_{0};
    std::mutex draw_mutex_;
    std::chrono::steady_clock::time_point start_, last_draw_;
    bool finished_ = false;
};

} // namespace gk
