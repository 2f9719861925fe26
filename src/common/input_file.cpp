// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "input_file.h"

#include <cerrno>
#include <cstring>

#include <sys/stat.h>

namespace gk {

std::string not_a_regular_file(const std::string& path)
{
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0)
        return errno == ENOENT ? "does not exist" : std::strerror(errno);
    if (S_ISREG(info.st_mode)) return {};
    if (S_ISDIR(info.st_mode)) return "is a folder, not a file";
    if (S_ISFIFO(info.st_mode)) return "is a fifo (named pipe), not a regular file";
    if (S_ISSOCK(info.st_mode)) return "is a socket, not a regular file";
    if (S_ISCHR(info.st_mode) || S_ISBLK(info.st_mode))
        return "is a device, not a regular file";
    return "is not a regular file";
}

} // namespace gk
