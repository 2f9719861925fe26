// Deep scanline output through the OpenEXR deep API (OIIO 2.4 can write deep
// EXR too, but its DeepData copies every sample once more; here the film's
// samples are laid out once, per channel, and handed to OpenEXR by pointer).
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>

#include "aov_output.h"
#include "common/atomic_output.h"
#include "gk/version.h"

namespace gk {

namespace {

/// The deep channels: name and how to read it from a DeepSample.
struct DeepChannel {
    const char* name;
    float (*value)(const DeepSample&);
};

const DeepChannel kDeepChannels[] = {
    {"R", [](const DeepSample& s) { return s.beauty.x; }},
    {"G", [](const DeepSample& s) { return s.beauty.y; }},
    {"B", [](const DeepSample& s) { return s.beauty.z; }},
    {"A", [](const DeepSample& s) { return s.alpha; }},
    {"Z", [](const DeepSample& s) { return s.z; }},
    {"ZBack", [](const DeepSample& s) { return s.z_back; }},
    {"direct.R", [](const DeepSample& s) { return s.direct.x; }},
    {"direct.G", [](const DeepSample& s) { return s.direct.y; }},
    {"direct.B", [](const DeepSample& s) { return s.direct.z; }},
    {"indirect.R", [](const DeepSample& s) { return s.indirect.x; }},
    {"indirect.G", [](const DeepSample& s) { return s.indirect.y; }},
    {"indirect.B", [](const DeepSample& s) { return s.indirect.z; }},
};
constexpr size_t kNumDeepChannels = sizeof(kDeepChannels) / sizeof(kDeepChannels[0]);

Imf::Header deep_header(const Film& film, const OutputMetadata& meta)
{
    Imf::Header header(film.width, film.height);
    header.setType(Imf::DEEPSCANLINE);
    header.compression() = Imf::ZIPS_COMPRESSION; // deep files allow NONE, RLE, ZIPS, ZIP
    for (const DeepChannel& c : kDeepChannels)
        header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
    header.insert("oiio:ColorSpace", Imf::StringAttribute("lin_rec709"));
    header.insert("gkrender:version", Imf::StringAttribute(GK_VERSION_STRING));
    header.insert("gkrender:scene", Imf::StringAttribute(meta.scene));
    header.insert("gkrender:spp", Imf::IntAttribute(meta.spp));
    header.insert("gkrender:seed", Imf::StringAttribute(std::to_string(meta.seed)));
    header.insert("gkrender:render_time",
                  Imf::FloatAttribute(float(meta.render_seconds)));
    return header;
}

} // namespace

bool write_deep_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    std::string& error)
{
    if (film.deep.empty()) {
        error = "the film holds no deep samples (render with deep output enabled)";
        return false;
    }
    const size_t npixels = size_t(film.width) * film.height;
    std::vector<unsigned int> counts(npixels);
    std::vector<size_t> offsets(npixels);
    size_t total = 0;
    for (size_t p = 0; p < npixels; ++p) {
        offsets[p] = total;
        counts[p]  = unsigned(film.deep[p].size());
        total += counts[p];
    }
    // Planar per-channel sample storage, and per-pixel pointers into it, as
    // DeepSlice wants them.
    std::vector<std::vector<float>> values(kNumDeepChannels, std::vector<float>(total));
    std::vector<std::vector<float*>> pointers(kNumDeepChannels,
                                              std::vector<float*>(npixels));
    for (size_t c = 0; c < kNumDeepChannels; ++c)
        for (size_t p = 0; p < npixels; ++p) {
            pointers[c][p] = values[c].data() + offsets[p];
            for (size_t s = 0; s < counts[p]; ++s)
                pointers[c][p][s] = kDeepChannels[c].value(film.deep[p][s]);
        }

    std::string temp = temporary_sibling(path);
    try {
        Imf::DeepScanLineOutputFile file(temp.c_str(), deep_header(film, meta));
        Imf::DeepFrameBuffer frame;
        frame.insertSampleCountSlice(
            Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()),
                       sizeof(unsigned int), sizeof(unsigned int) * film.width));
        for (size_t c = 0; c < kNumDeepChannels; ++c)
            frame.insert(kDeepChannels[c].name,
                         Imf::DeepSlice(
                             Imf::FLOAT, reinterpret_cast<char*>(pointers[c].data()),
                             sizeof(float*), sizeof(float*) * film.width, sizeof(float)));
        file.setFrameBuffer(frame);
        file.writePixels(film.height);
    } catch (const std::exception& e) {
        error = std::string("cannot write deep EXR '") + path + "': " + e.what();
        discard_temporary(temp);
        return false;
    }
    return commit_temporary(temp, path, error);
}

} // namespace gk
