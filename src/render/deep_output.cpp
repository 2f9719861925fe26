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

#include <functional>
#include <stdexcept>

#include "aov_output.h"
#include "gk/version.h"

namespace gk {

namespace {

/// A deep channel: its name and how to read it from a DeepSample.
struct DeepChannel {
    std::string name;
    std::function<float(const DeepSample&)> value;
};

/// A deep sample's colour for one of the layers the AOV list marks deep.
const RGB& deep_colour(const DeepSample& s, Aov id)
{
    switch (id) {
    case Aov::beauty:
        return s.beauty;
    case Aov::direct:
        return s.direct;
    case Aov::indirect:
        return s.indirect;
    default:
        throw std::logic_error("layer has no deep samples");
    }
}

/// A, Z and ZBack, which every deep sample has, and the R,G,B of each layer
/// the AOV list marks deep.
std::vector<DeepChannel> deep_channels()
{
    std::vector<DeepChannel> out = {
        {"A", [](const DeepSample& s) { return s.alpha; }},
        {"Z", [](const DeepSample& s) { return s.z; }},
        {"ZBack", [](const DeepSample& s) { return s.z_back; }},
    };
    for (const AovLayer& layer : aov_layers()) {
        if (!layer.deep) continue;
        for (int c = 0; c < 3; ++c) // the beauty's A is the sample's alpha
            out.push_back(
                {aov_channel_name(layer.id, c), [id = layer.id, c](const DeepSample& s) {
                     return deep_colour(s, id)[c];
                 }});
    }
    return out;
}

Imf::Header deep_header(const Film& film, const OutputMetadata& meta,
                        const std::vector<DeepChannel>& channels)
{
    Imf::Header header(film.width, film.height);
    header.setType(Imf::DEEPSCANLINE);
    header.compression() = Imf::ZIPS_COMPRESSION; // deep files allow NONE, RLE, ZIPS, ZIP
    for (const DeepChannel& c : channels)
        header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
    header.insert("oiio:ColorSpace", Imf::StringAttribute("lin_rec709"));
    header.insert("gkrender:version", Imf::StringAttribute(GK_VERSION_STRING));
    header.insert("gkrender:scene", Imf::StringAttribute(meta.scene));
    header.insert("gkrender:spp", Imf::IntAttribute(meta.spp));
    if (meta.spp_requested > meta.spp)
        header.insert("gkrender:spp_requested", Imf::IntAttribute(meta.spp_requested));
    header.insert("gkrender:seed", Imf::StringAttribute(std::to_string(meta.seed)));
    header.insert("gkrender:render_time",
                  Imf::FloatAttribute(float(meta.render_seconds)));
    if (meta.camera) {
        Imf::addWorldToCamera(header, meta.camera->world_to_camera);
        Imf::addWorldToNDC(header, meta.camera->world_to_ndc);
    }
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
    const std::vector<DeepChannel> channels = deep_channels();
    const size_t num_channels               = channels.size();
    const size_t npixels                    = film.pixels();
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
    std::vector<std::vector<float>> values(num_channels, std::vector<float>(total));
    std::vector<std::vector<float*>> pointers(num_channels, std::vector<float*>(npixels));
    for (size_t c = 0; c < num_channels; ++c)
        for (size_t p = 0; p < npixels; ++p) {
            pointers[c][p] = values[c].data() + offsets[p];
            for (size_t s = 0; s < counts[p]; ++s)
                pointers[c][p][s] = channels[c].value(film.deep[p][s]);
        }

    try {
        Imf::DeepScanLineOutputFile file(path.c_str(), deep_header(film, meta, channels));
        Imf::DeepFrameBuffer frame;
        frame.insertSampleCountSlice(
            Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()),
                       sizeof(unsigned int), sizeof(unsigned int) * film.width));
        for (size_t c = 0; c < num_channels; ++c)
            frame.insert(channels[c].name,
                         Imf::DeepSlice(
                             Imf::FLOAT, reinterpret_cast<char*>(pointers[c].data()),
                             sizeof(float*), sizeof(float*) * film.width, sizeof(float)));
        file.setFrameBuffer(frame);
        file.writePixels(film.height);
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    return true;
}

} // namespace gk
