// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "progress.h"

#include <cstdio>
#include <unistd.h>

namespace gk {

ProgressBar::ProgressBar(std::string label, long long total_work, bool enabled)
    : label_(std::move(label)), total_(total_work > 0 ? total_work : 1),
      enabled_(enabled && ::isatty(::fileno(stderr))),
      start_(std::chrono::steady_clock::now()), last_draw_(start_)
{
}

ProgressBar::~ProgressBar()
{
    finish();
}

void ProgressBar::advance(long long work_done)
{
    long long done = done_.fetch_add(work_done) + work_done;
    if (!enabled_) return;
    // last_draw_ is read and written only under the lock.
    std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    auto now = std::chrono::steady_clock::now();
    if (now - last_draw_ < std::chrono::milliseconds(100) && done < total_) return;
    last_draw_ = now;
    draw(done);
}

void ProgressBar::draw(long long done)
{
    constexpr int width = 40;
    double fraction     = double(done) / double(total_);
    double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    int filled = int(fraction * width);
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%  %.1fs elapsed, ETA %.1fs ",
                 label_.c_str(), filled, "########################################",
                 width - filled, "", int(fraction * 100), elapsed, eta);
    std::fflush(stderr);
}

void ProgressBar::finish()
{
    if (!enabled_ || finished_) return;
    finished_ = true;
    draw(total_);
    std::fputc('\n', stderr);
}

void ProgressBar::stop()
{
    if (!enabled_ || finished_) return;
    finished_ = true;
    draw(done_.load());
    std::fputc('\n', stderr);
}

} // namespace gk
