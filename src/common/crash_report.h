// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Names the culprit of a crash. Code that runs what we did not write (a
// filter plugin's descriptor and run) holds a CrashAttribution; a fatal
// signal meanwhile prints which code crashed and where, removes the
// temporaries of writes in progress, and lets the process die of the signal
// as it would have (status 128 + N, a core dump where enabled). One thread
// at a time: the culprit is one per process, as the plugin calls are.
#pragma once

#include <string>

namespace gk {

class CrashAttribution {
public:
    /// `culprit` completes "crashed in ...", e.g. "filter plugin 'x' (x.so), in run".
    explicit CrashAttribution(const std::string& culprit);
    ~CrashAttribution();
    CrashAttribution(const CrashAttribution&)            = delete;
    CrashAttribution& operator=(const CrashAttribution&) = delete;

private:
    std::string previous_; // an enclosing attribution, restored at the end
};

} // namespace gk
