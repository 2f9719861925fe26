#include "atomic_output.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

namespace gk {

using namespace OIIO;

std::string temporary_sibling(const std::string& final_path)
{
    std::string dir = Filesystem::parent_path(final_path);
    std::string stem =
        Filesystem::filename(Filesystem::replace_extension(final_path, ""));
    std::string ext  = Filesystem::extension(final_path);
    std::string name = Strutil::fmt::format(".{}.tmp{}{}", stem, ::getpid(), ext);
    return dir.empty() ? name : dir + "/" + name;
}

bool commit_temporary(const std::string& temp_path, const std::string& final_path,
                      std::string& error)
{
    if (std::rename(temp_path.c_str(), final_path.c_str()) == 0) return true;
    error = Strutil::fmt::format("cannot rename '{}' to '{}': {}", temp_path, final_path,
                                 std::strerror(errno));
    discard_temporary(temp_path);
    return false;
}

void discard_temporary(const std::string& temp_path) noexcept
{
    std::remove(temp_path.c_str());
}

bool directory_is_writable(const std::string& path, std::string& error)
{
    std::string dir = Filesystem::parent_path(path);
    if (dir.empty()) dir = ".";
    if (!Filesystem::is_directory(dir)) {
        error = Strutil::fmt::format("directory '{}' does not exist", dir);
        return false;
    }
    if (::access(dir.c_str(), W_OK) != 0) {
        error = Strutil::fmt::format("directory '{}' is not writable: {}", dir,
                                     std::strerror(errno));
        return false;
    }
    return true;
}

} // namespace gk
