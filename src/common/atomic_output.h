// Outputs are written beside their final name and renamed into place, so an
// interrupted or failed write never leaves a truncated file under the real name.
#pragma once

#include <string>

namespace gk {

/// A temporary path in the same directory as `final_path` (so the rename is
/// atomic on one filesystem) that keeps the extension, because OIIO picks the
/// file format from it.
std::string temporary_sibling(const std::string& final_path);

/// Renames `temp_path` onto `final_path`. On failure removes the temporary,
/// returns false and fills `error`.
bool commit_temporary(const std::string& temp_path, const std::string& final_path,
                      std::string& error);

/// Removes a temporary after a failed write; never throws.
void discard_temporary(const std::string& temp_path) noexcept;

/// True if a file could be created in the directory of `path` (used to
/// refuse an unwritable output before hours of work, not as a guarantee).
bool directory_is_writable(const std::string& path, std::string& error);

} // namespace gk
