// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Outputs are written beside their final name, checked, flushed to disk and
// renamed into place, so an interrupted or failed write never leaves a
// truncated file under the real name; SIGINT, SIGTERM and SIGHUP remove the
// temporaries of writes in progress.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace gk {

/// A temporary path in the same directory as `final_path` (so the rename is
/// atomic on one filesystem) that keeps the extension, because OIIO picks the
/// file format from it.
std::string temporary_sibling(const std::string& final_path);

/// Checks a written temporary (for formats whose writers do not report
/// failed writes); false with `error` set if it is not a whole file.
using OutputCheck = std::function<bool(const std::string& temp_path, std::string& error)>;

/// Flushes `temp_path` to disk (fsync, where a full disk shows), runs
/// `check` if given, and renames it onto `final_path`. On failure removes the
/// temporary, returns false and fills `error`.
bool commit_temporary(const std::string& temp_path, const std::string& final_path,
                      std::string& error, const OutputCheck& check = {});

/// The outputs of one run, all or nothing: each is written to its temporary,
/// then commit() flushes and checks every one before renaming any (only a
/// rename failing after others, a disk error, can leave part of a batch).
/// What is not committed is removed when the batch goes.
class OutputBatch {
public:
    OutputBatch()                              = default;
    OutputBatch(const OutputBatch&)            = delete;
    OutputBatch& operator=(const OutputBatch&) = delete;
    ~OutputBatch();

    /// The temporary to write for `final_path`, checked by `check` at commit.
    std::string add(const std::string& final_path, OutputCheck check = {});
    bool commit(std::string& error);

private:
    struct Output {
        std::string temp, final_path;
        OutputCheck check;
    };
    std::vector<Output> outputs_;
};

/// Installs the SIGINT, SIGTERM and SIGHUP handlers that remove the
/// temporaries of writes in progress (once; the first write does it too).
/// A handler that means to defer to them installs them first.
void install_temporary_cleanup();

/// Removes the temporaries of every write in progress; async-signal-safe
/// (unlink only), for fatal-signal handlers.
void remove_temporaries_in_signal_handler() noexcept;

/// Removes a temporary after a failed write; never throws.
void discard_temporary(const std::string& temp_path) noexcept;

/// True if a file could be created in the directory of `path` (used to
/// refuse an unwritable output before hours of work, not as a guarantee).
bool directory_is_writable(const std::string& path, std::string& error);

/// What a careful writer does with what is already at `path`: a symlink is
/// written through (its target replaced, the link kept); a fifo, socket or
/// device, a folder, a read-only file and a dangling symlink are refused
/// (false, `error` set); a regular file is replaced, and other hard links
/// to it keep the old image. Checks directory_is_writable too.
bool output_is_writable(const std::string& path, std::string& error);

/// The file a write to `path` replaces: the target of a symlink, else `path`.
std::string output_target(const std::string& path);

} // namespace gk
