// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "sample_sums_file.h"

#include <cstdio>
#include <cstring>
#include <memory>

#include <OpenImageIO/strutil.h>

namespace gk {

namespace Strutil = OIIO::Strutil;

namespace {

constexpr char kMagic[8]            = {'G', 'K', 'H', 'A', 'L', 'F', '0', '1'};
constexpr uint32_t kMostHeaderBytes = 1 << 20;

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

File open_file(const std::string& path, const char* mode)
{
    return File(std::fopen(path.c_str(), mode), &std::fclose);
}

std::string byte_order()
{
    const uint32_t probe = 1;
    uint8_t first_byte   = 0;
    std::memcpy(&first_byte, &probe, 1);
    return first_byte == 1 ? "little" : "big";
}

std::string header_text(const HalfRenderHeader& h)
{
    std::string text = Strutil::fmt::format(
        "render_key={}\nwidth={}\nheight={}\nspp={}\nhalf={}\nrecord_bytes={}\n"
        "byte_order={}\n",
        h.render_key, h.width, h.height, h.spp, half_name(h.half), sizeof(HalfSums),
        byte_order());
    for (const auto& [name, value] : h.attributes)
        text += "attribute." + name + "=" + value + "\n";
    return text;
}

/// The header's lines as a map; false where a line has no '='.
bool parse_lines(const std::string& text, std::map<std::string, std::string>& fields)
{
    for (const std::string& line : Strutil::splits(text, "\n")) {
        if (line.empty()) continue;
        const size_t eq = line.find('=');
        if (eq == std::string::npos) return false;
        fields[line.substr(0, eq)] = line.substr(eq + 1);
    }
    return true;
}

bool parse_header(const std::map<std::string, std::string>& fields, HalfRenderHeader& h,
                  std::string& problem)
{
    auto field = [&](const char* key) {
        auto it = fields.find(key);
        return it == fields.end() ? std::string() : it->second;
    };
    if (field("record_bytes") != std::to_string(sizeof(HalfSums)) ||
        field("byte_order") != byte_order()) {
        problem = Strutil::fmt::format(
            "it was written by a build with another memory layout ({} bytes a pixel, {} "
            "endian; this build has {}, {}): join it on a machine like the one that "
            "rendered it",
            field("record_bytes"), field("byte_order"), sizeof(HalfSums), byte_order());
        return false;
    }
    h.render_key           = field("render_key");
    h.width                = Strutil::stoi(field("width"));
    h.height               = Strutil::stoi(field("height"));
    h.spp                  = Strutil::stoi(field("spp"));
    const std::string half = field("half");
    h.half                 = half == "a"   ? SampleSums::kEven
                             : half == "b" ? SampleSums::kOdd
                                           : SampleSums::kBoth;
    if (h.width <= 0 || h.height <= 0 || h.spp <= 0 || h.half == SampleSums::kBoth) {
        problem = "its header lacks the image size, the spp or the half";
        return false;
    }
    for (const auto& [key, value] : fields)
        if (Strutil::starts_with(key, "attribute.")) h.attributes[key.substr(10)] = value;
    return true;
}

/// Opens `path` and reads its header; leaves the file at the first record.
File open_half(const std::string& path, HalfRenderHeader& header, std::string& error)
{
    auto failed = [&](const std::string& why) {
        error = "'" + path + "' is not a half render of gkrender (--sample-half): " + why;
        return File(nullptr, &std::fclose);
    };
    File file = open_file(path, "rb");
    if (!file) {
        error = "cannot read '" + path + "': " + std::strerror(errno);
        return file;
    }
    char magic[8];
    uint8_t length_bytes[4];
    if (std::fread(magic, 1, 8, file.get()) != 8 || std::memcmp(magic, kMagic, 8) != 0)
        return failed("it does not start with GKHALF01");
    if (std::fread(length_bytes, 1, 4, file.get()) != 4) return failed("it is truncated");
    const uint32_t length = uint32_t(length_bytes[0]) | uint32_t(length_bytes[1]) << 8 |
                            uint32_t(length_bytes[2]) << 16 |
                            uint32_t(length_bytes[3]) << 24;
    if (length > kMostHeaderBytes) return failed("its header length is implausible");
    std::string text(length, '\0');
    if (std::fread(text.data(), 1, length, file.get()) != length)
        return failed("its header is truncated");
    std::map<std::string, std::string> fields;
    std::string problem;
    if (!parse_lines(text, fields)) return failed("its header is not key=value lines");
    if (!parse_header(fields, header, problem)) return failed(problem);
    return file;
}

} // namespace

bool write_half_sums(const SampleSums& sums, const HalfRenderHeader& header,
                     const std::string& path, std::string& error)
{
    File file = open_file(path, "wb");
    if (!file) {
        error = std::strerror(errno);
        return false;
    }
    const std::string text        = header_text(header);
    const uint32_t length         = uint32_t(text.size());
    const uint8_t length_bytes[4] = {uint8_t(length), uint8_t(length >> 8),
                                     uint8_t(length >> 16), uint8_t(length >> 24)};
    bool ok                       = std::fwrite(kMagic, 1, 8, file.get()) == 8 &&
              std::fwrite(length_bytes, 1, 4, file.get()) == 4 &&
              std::fwrite(text.data(), 1, text.size(), file.get()) == text.size();
    const int half = int(header.half);
    for (size_t p = 0; ok && p < sums.pixels.size(); ++p)
        ok =
            std::fwrite(&sums.pixels[p].half[half], sizeof(HalfSums), 1, file.get()) == 1;
    ok = std::fflush(file.get()) == 0 && ok;
    // A network filesystem may report a failed write only at close.
    ok = std::fclose(file.release()) == 0 && ok;
    if (!ok) error = std::strerror(errno);
    return ok;
}

bool read_half_header(const std::string& path, HalfRenderHeader& header,
                      std::string& error)
{
    return bool(open_half(path, header, error));
}

bool half_file_is_whole(const std::string& path, std::string& error)
{
    HalfRenderHeader header;
    File file = open_half(path, header, error);
    if (!file) return false;
    const long records = std::ftell(file.get());
    std::fseek(file.get(), 0, SEEK_END);
    const long expected =
        records + long(size_t(header.width) * header.height * sizeof(HalfSums));
    if (records < 0 || std::ftell(file.get()) != expected) {
        error = Strutil::fmt::format("'{}' holds {} bytes, not the {} its header gives",
                                     path, std::ftell(file.get()), expected);
        return false;
    }
    return true;
}

bool read_half_sums(const std::string& path, const HalfRenderHeader& header,
                    SampleSums& sums, std::string& error)
{
    HalfRenderHeader read;
    File file = open_half(path, read, error);
    if (!file) return false;
    const size_t pixels = size_t(header.width) * header.height;
    if (sums.pixels.size() != pixels) {
        error = "'" + path + "' does not match the image it is joined into";
        return false;
    }
    const int half = int(header.half);
    for (size_t p = 0; p < pixels; ++p)
        if (std::fread(&sums.pixels[p].half[half], sizeof(HalfSums), 1, file.get()) !=
            1) {
            error =
                Strutil::fmt::format("'{}' is truncated: it holds {} of the {} pixels "
                                     "its header gives (a copy that did not finish?)",
                                     path, p, pixels);
            return false;
        }
    if (std::fgetc(file.get()) != EOF) {
        error = "'" + path + "' is longer than its header says: not a whole half render";
        return false;
    }
    return true;
}

} // namespace gk
