// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The process's peak resident memory, for --runstats.
#pragma once

namespace gk {

/// The most memory this process has held resident so far, in bytes
/// (getrusage's ru_maxrss). Not Sysutil::memory_used, which is the resident
/// memory now.
double peak_resident_bytes();

} // namespace gk
