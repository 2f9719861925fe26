// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "atomic_output.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

namespace gk {

using namespace OIIO;

namespace {

// The temporaries of writes in progress, for the signal handler, which may
// only read plain memory and call async-signal-safe functions (unlink).
constexpr int kSlots = 64;
struct TemporarySlot {
    std::atomic<bool> used{false};
    char path[4096];
};
TemporarySlot g_temporaries[kSlots];
std::mutex g_slots_mutex;

extern "C" void remove_temporaries_and_reraise(int signal_number)
{
    remove_temporaries_in_signal_handler();
    // SA_RESETHAND restored the default action: die of the same signal, so
    // the parent sees the usual status (130 for SIGINT).
    ::raise(signal_number);
}

// A library that ends the process with exit() mid-write (libjpeg on a full
// disk) would leave the temporary: exit still runs this.
void remove_temporaries_at_exit()
{
    for (TemporarySlot& slot : g_temporaries)
        if (slot.used.load(std::memory_order_acquire)) {
            std::fprintf(stderr,
                         "error: a write did not finish (the image library ended "
                         "the program); removed '%s'\n",
                         slot.path);
            ::unlink(slot.path);
        }
}

} // namespace

void install_temporary_cleanup()
{
    static std::once_flag once;
    std::call_once(once, [] {
        std::atexit(remove_temporaries_at_exit);
        // SIGXFSZ: a write past `ulimit -f`; SIGQUIT: Ctrl-\.
        for (int signal_number : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGXFSZ}) {
            struct sigaction previous {};
            ::sigaction(signal_number, nullptr, &previous);
            if (previous.sa_handler != SIG_DFL) continue; // someone else's, or ignored
            struct sigaction action {};
            action.sa_handler = remove_temporaries_and_reraise;
            action.sa_flags   = SA_RESETHAND;
            sigemptyset(&action.sa_mask);
            ::sigaction(signal_number, &action, nullptr);
        }
    });
}

namespace {

void register_temporary(const std::string& path)
{
    install_temporary_cleanup();
    if (path.size() >= sizeof(TemporarySlot::path)) return;
    std::lock_guard<std::mutex> lock(g_slots_mutex);
    for (TemporarySlot& slot : g_temporaries)
        if (!slot.used.load(std::memory_order_relaxed)) {
            std::memcpy(slot.path, path.c_str(), path.size() + 1);
            slot.used.store(true, std::memory_order_release);
            return;
        }
}

void unregister_temporary(const std::string& path)
{
    std::lock_guard<std::mutex> lock(g_slots_mutex);
    for (TemporarySlot& slot : g_temporaries)
        if (slot.used.load(std::memory_order_relaxed) && path == slot.path)
            slot.used.store(false, std::memory_order_release);
}

/// fsync: the data reach the disk, or the error (ENOSPC, EIO) shows here.
bool flush_to_disk(const std::string& path, std::string& error)
{
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
        error = Strutil::fmt::format("cannot flush '{}' to disk: {}", path,
                                     std::strerror(errno));
        if (fd >= 0) ::close(fd);
        return false;
    }
    ::close(fd);
    return true;
}

} // namespace

void remove_temporaries_in_signal_handler() noexcept
{
    for (TemporarySlot& slot : g_temporaries)
        if (slot.used.load(std::memory_order_acquire)) ::unlink(slot.path);
}

std::string output_target(const std::string& path)
{
    struct stat link {};
    if (::lstat(path.c_str(), &link) != 0 || !S_ISLNK(link.st_mode)) return path;
    char* real = ::realpath(path.c_str(), nullptr);
    if (!real) return path;
    std::string target = real;
    std::free(real);
    return target;
}

std::string temporary_sibling(const std::string& final_path)
{
    const std::string target = output_target(final_path);
    std::string dir          = Filesystem::parent_path(target);
    std::string stem = Filesystem::filename(Filesystem::replace_extension(target, ""));
    std::string ext  = Filesystem::extension(target);
    // The PID and a count make it unique among processes and among this
    // process's outputs, whose stems may be cut alike: the stem is cut where
    // the temporary's name would pass NAME_MAX, which a valid final name of
    // 250 bytes did.
    static std::atomic<unsigned> count{0};
    const std::string tag = Strutil::fmt::format(".tmp{}-{}", ::getpid(), count++);
    std::string name      = "." + stem + tag + ext;
    if (name.size() > NAME_MAX) {
        stem.resize(stem.size() - std::min(stem.size(), name.size() - NAME_MAX));
        name = "." + stem + tag + ext;
    }
    std::string path = dir.empty() ? name : dir + "/" + name;
    register_temporary(path);
    return path;
}

namespace {

/// The data on disk and read back: what must hold before a rename.
bool prepare_commit(const std::string& temp_path, const std::string& final_path,
                    std::string& error, const OutputCheck& check)
{
    std::string problem;
    bool whole = false;
    try { // a check may throw (bad_alloc reading a huge image back)
        whole =
            flush_to_disk(temp_path, problem) && (!check || check(temp_path, problem));
    } catch (const std::exception& e) {
        problem = std::string("checking it failed: ") + e.what();
    }
    if (whole) return true;
    error = Strutil::fmt::format("cannot write '{}': {}", final_path, problem);
    return false;
}

} // namespace

bool commit_temporary(const std::string& temp_path, const std::string& final_path,
                      std::string& error, const OutputCheck& check)
{
    if (!prepare_commit(temp_path, final_path, error, check)) {
        discard_temporary(temp_path);
        return false;
    }
    if (std::rename(temp_path.c_str(), output_target(final_path).c_str()) == 0) {
        unregister_temporary(temp_path);
        return true;
    }
    error = Strutil::fmt::format("cannot rename '{}' to '{}': {}", temp_path, final_path,
                                 std::strerror(errno));
    discard_temporary(temp_path);
    return false;
}

void discard_temporary(const std::string& temp_path) noexcept
{
    std::remove(temp_path.c_str());
    try {
        unregister_temporary(temp_path);
    } catch (...) { // a mutex error; the slot stays, and the file is gone anyway
    }
}

OutputBatch::~OutputBatch()
{
    for (const Output& output : outputs_)
        discard_temporary(output.temp);
}

std::string OutputBatch::add(const std::string& final_path, OutputCheck check)
{
    outputs_.push_back({temporary_sibling(final_path), final_path, std::move(check)});
    return outputs_.back().temp;
}

bool OutputBatch::commit(std::string& error)
{
    // A rename can still fail after others were done (a disk error); what
    // can be foreseen, a folder in the way, is refused before any rename.
    for (const Output& output : outputs_)
        if (Filesystem::is_directory(output.final_path)) {
            error = Strutil::fmt::format("cannot write '{}': it is a folder",
                                         output.final_path);
            return false;
        }
    for (const Output& output : outputs_)
        if (!prepare_commit(output.temp, output.final_path, error, output.check))
            return false; // the destructor removes every temporary
    for (size_t k = 0; k < outputs_.size(); ++k)
        if (!commit_temporary(outputs_[k].temp, outputs_[k].final_path, error)) {
            outputs_.erase(outputs_.begin(), outputs_.begin() + long(k) + 1);
            return false;
        }
    outputs_.clear();
    return true;
}

bool output_is_writable(const std::string& path, std::string& error)
{
    if (!directory_is_writable(output_target(path), error)) return false;
    struct stat link {};
    if (::lstat(path.c_str(), &link) != 0) return true; // a new file
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0) { // a symlink that leads nowhere
        std::error_code ignored;
        error = errno == ELOOP
                    ? std::string("it is a loop of symlinks")
                    : Strutil::fmt::format(
                          "it is a symlink to a missing '{}'",
                          std::filesystem::read_symlink(path, ignored).string());
        return false;
    }
    if (S_ISDIR(info.st_mode)) {
        error = "it is a folder";
        return false;
    }
    if (!S_ISREG(info.st_mode)) {
        error = Strutil::fmt::format(
            "it is a {}, not a file: images are written to files only",
            S_ISFIFO(info.st_mode)   ? "fifo"
            : S_ISSOCK(info.st_mode) ? "socket"
                                     : "device");
        return false;
    }
    // By its mode too: root may write anything, and is asked not to here.
    if (::access(path.c_str(), W_OK) != 0 || (info.st_mode & 0222) == 0) {
        error = Strutil::fmt::format(
            "it is read-only (mode {:o}), and is not replaced: chmod u+w it, or write "
            "another name",
            info.st_mode & 0777);
        return false;
    }
    return true;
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
