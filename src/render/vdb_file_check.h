// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A structural check of an OpenVDB file before OpenVDB reads it: OpenVDB
// trusts the sizes it reads, so a truncated file cost 16.6 GB of memory and
// 48 s before failing with a 4 GB message. The grid descriptors at the head
// of each grid say where its data end; a file shorter than that is refused.
#pragma once

#include <string>

namespace gk {

/// Throws std::runtime_error naming `path` if its header, grid descriptors
/// or grid metadata are unreadable, a grid's data run past the end of the
/// file, or it is of a format that cannot be checked (older than OpenVDB's
/// format 222, from 2013, or written as a stream without grid offsets).
void check_vdb_file(const std::string& path);

} // namespace gk
