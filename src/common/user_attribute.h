// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Header attributes a user adds (gkrender --attrib, gkdenoise --attrib): a
// farm's or a pipeline's record of what made a file.
#pragma once

#include <string>

namespace gk {

/// False with `error` set where `name` is one of OpenEXR's required or
/// structural attributes, one of gkrender's own ("gkrender:..."), empty, or
/// holds '=' or a line break, or where `value` is more than one line (half
/// renders keep attributes as "name=value" lines).
bool check_user_attribute(const std::string& name, const std::string& value,
                          std::string& error);

} // namespace gk
