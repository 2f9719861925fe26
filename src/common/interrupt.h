// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Ctrl-C as a request rather than an end: while an InterruptRequest lives,
// the first SIGINT only sets a flag that long work polls at its safe points
// (gkrender finishes the pass in progress and writes what it has), and a
// second SIGINT ends the program at once, removing the temporaries of writes
// in progress, as an unhandled one would. One request at a time per process.
#pragma once

#include <atomic>

namespace gk {

class InterruptRequest {
public:
    /// Installs the handler; `notice` is printed when the first SIGINT
    /// arrives. A SIGINT that the parent set to be ignored stays ignored.
    explicit InterruptRequest(const char* notice);
    ~InterruptRequest(); // restores the previous handler
    InterruptRequest(const InterruptRequest&)            = delete;
    InterruptRequest& operator=(const InterruptRequest&) = delete;

    /// Set once the first SIGINT has arrived.
    const std::atomic<bool>& flag() const;
    bool requested() const { return flag().load(std::memory_order_relaxed); }
};

} // namespace gk
