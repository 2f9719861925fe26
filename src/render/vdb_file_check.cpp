// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "vdb_file_check.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <stdexcept>

#include <OpenImageIO/strutil.h>

#include "common/echo.h"

namespace gk {

using OIIO::Strutil::fmt::format;

namespace {

// OpenVDB's archive layout (openvdb/io/Archive.cc, GridDescriptor.cc): a
// header, the file's metadata, the grid count, then per grid a descriptor
// (names, then the offsets of its metadata, data blocks and end), whose end
// offset is where the next descriptor starts.
constexpr int64_t kMagic             = 0x56444220;
constexpr uint32_t kFirstChecked     = 222;
constexpr uint32_t kLastKnown        = 300; // 224 in OpenVDB 10; room to grow
constexpr uint32_t kLongestString    = 1 << 20;
constexpr int32_t kMostGridsOrFields = 1 << 20;

class Reader {
public:
    Reader(const std::string& path) : path_(path), in_(path, std::ios::binary)
    {
        if (!in_) throw std::runtime_error(format("cannot open OpenVDB file '{}'", path));
        in_.seekg(0, std::ios::end);
        size_  = int64_t(in_.tellg());
        limit_ = size_;
        in_.seekg(0);
    }
    int64_t size() const { return size_; }
    /// Reads past `end` are corrupt (the end of one grid's metadata).
    void limit_to(int64_t end) { limit_ = std::min(end, size_); }

    template <typename T>
    T value(const char* what)
    {
        T v{};
        if (!in_.read(reinterpret_cast<char*>(&v), sizeof v)) corrupt(what);
        return v;
    }
    std::string text(const char* what)
    {
        const uint32_t length = value<uint32_t>(what);
        if (length > kLongestString || int64_t(in_.tellg()) + length > limit_)
            corrupt(what);
        std::string s(length, '\0');
        if (!in_.read(s.data(), length)) corrupt(what);
        return s;
    }
    void skip(int64_t bytes, const char* what)
    {
        if (bytes < 0 || int64_t(in_.tellg()) + bytes > limit_) corrupt(what);
        in_.seekg(bytes, std::ios::cur);
    }
    void seek(int64_t position, const char* what)
    {
        if (position < 0 || position > size_) corrupt(what);
        in_.seekg(position);
    }
    [[noreturn]] void corrupt(const char* what) const
    {
        throw std::runtime_error(format("OpenVDB file '{}' ({} bytes) is truncated or "
                                        "corrupt: its {} cannot be read",
                                        echoed(path_), size_, what));
    }
    [[noreturn]] void truncated(const std::string& grid, int64_t end) const
    {
        throw std::runtime_error(
            format("OpenVDB file '{}' is truncated: grid '{}' ends at "
                   "byte {} but the file has {} bytes; write it "
                   "again",
                   echoed(path_), echoed(grid), end, size_));
    }

private:
    std::string path_;
    std::ifstream in_;
    int64_t size_ = 0, limit_ = 0;
};

/// A metadata map: a count, then name, type and sized value per entry.
void read_metadata(Reader& r)
{
    const int32_t fields = r.value<int32_t>("metadata count");
    if (fields < 0 || fields > kMostGridsOrFields) r.corrupt("metadata count");
    for (int32_t i = 0; i < fields; ++i) {
        r.text("metadata name");
        r.text("metadata type");
        r.skip(r.value<int32_t>("metadata size"), "metadata value");
    }
}

} // namespace

void check_vdb_file(const std::string& path)
{
    Reader r(path);
    if (r.value<int64_t>("magic number") != kMagic)
        throw std::runtime_error(
            format("'{}' is not an OpenVDB file (no VDB magic number)", path));
    // Older formats, and grids written as a stream (no offsets), cannot be
    // checked, and OpenVDB would trust whatever sizes it reads from them
    // (a fuzzed version 0 file cost 5.5 GB): they are refused.
    const uint32_t version = r.value<uint32_t>("format version");
    if (version < kFirstChecked || version > kLastKnown)
        throw std::runtime_error(
            format("OpenVDB file '{}' has file format {}; gkrender reads formats {} to "
                   "{} (OpenVDB "
                   "2.2 and later): re-save it with a current OpenVDB",
                   path, version, kFirstChecked, kLastKnown));
    r.skip(8, "library version");
    const bool offsets = r.value<char>("grid offset flag") != 0;
    r.skip(36, "UUID");
    read_metadata(r);
    if (!offsets)
        throw std::runtime_error(
            format("OpenVDB file '{}' was written as a stream, without "
                   "grid offsets: re-save it as a file",
                   path));
    const int32_t grids = r.value<int32_t>("grid count");
    if (grids < 0 || grids > kMostGridsOrFields) r.corrupt("grid count");
    for (int32_t i = 0; i < grids; ++i) {
        const std::string name = r.text("grid name");
        r.text("grid type");
        r.text("grid instance parent");
        const int64_t grid_pos = r.value<int64_t>("grid position");
        const int64_t data_pos = r.value<int64_t>("grid data position");
        const int64_t end      = r.value<int64_t>("grid end position");
        if (end > r.size()) r.truncated(name.substr(0, name.find('\x1e')), end);
        if (grid_pos < 0 || grid_pos > data_pos || data_pos > end)
            r.corrupt("grid positions");
        // The grid's own metadata and transform name lie between its start
        // and its data: OpenVDB allocates the sizes it reads there.
        r.seek(grid_pos, "grid position");
        r.limit_to(data_pos);
        r.value<uint32_t>("grid compression");
        read_metadata(r);
        r.text("grid transform type");
        r.limit_to(r.size());
        r.seek(end, "grid end position");
    }
}

} // namespace gk
