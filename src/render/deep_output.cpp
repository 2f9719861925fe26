// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Deep scanline output through the OpenEXR deep API (OIIO 2.4 can write deep
// EXR too, but its DeepData copies every sample once more; here the film's
// samples are laid out per channel a band of rows at a time, and handed to
// OpenEXR by pointer).
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <algorithm>
#include <cstdint>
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
    for (const auto& [name, value] : meta.attributes)
        header.insert(name, Imf::StringAttribute(value));
    if (meta.camera) {
        Imf::addWorldToCamera(header, meta.camera->world_to_camera);
        Imf::addWorldToNDC(header, meta.camera->world_to_ndc);
    }
    return header;
}

/// Rows written at a time: the planar copy OpenEXR reads is made one band at
/// a time, so the writer adds a band's worth of memory to the film's deep
/// samples, not a second copy of all of them.
constexpr int kBandRows = 64;

/// One band of rows as DeepFrameBuffer wants it: per channel, the band's
/// samples in one planar array and a pointer per pixel into it.
struct DeepBand {
    std::vector<unsigned int> counts;
    std::vector<std::vector<float>> values;
    std::vector<std::vector<float*>> pointers;

    void fill(const Film& film, const std::vector<DeepChannel>& channels, int y0,
              int rows)
    {
        const size_t first = film.index(0, y0), npixels = size_t(rows) * film.width;
        counts.resize(npixels);
        size_t total = 0;
        for (size_t p = 0; p < npixels; ++p) {
            counts[p] = unsigned(film.deep[first + p].size());
            total += counts[p];
        }
        values.resize(channels.size());
        pointers.resize(channels.size());
        for (size_t c = 0; c < channels.size(); ++c) {
            values[c].resize(total);
            pointers[c].resize(npixels);
            float* next = values[c].data();
            for (size_t p = 0; p < npixels; ++p) {
                pointers[c][p] = next;
                for (const DeepSample& sample : film.deep[first + p])
                    *next++ = channels[c].value(sample);
            }
        }
    }

    /// Slices whose pixel (x, y) of the whole image is this band's pixel
    /// (x, y - y0): OpenEXR indexes a slice from its base by absolute row.
    Imf::DeepFrameBuffer frame_buffer(const std::vector<DeepChannel>& channels, int width,
                                      int y0)
    {
        auto based = [&](void* band_start, size_t pixel_bytes) {
            return reinterpret_cast<char*>(reinterpret_cast<uintptr_t>(band_start) -
                                           uintptr_t(y0) * width * pixel_bytes);
        };
        Imf::DeepFrameBuffer frame;
        frame.insertSampleCountSlice(
            Imf::Slice(Imf::UINT, based(counts.data(), sizeof(unsigned int)),
                       sizeof(unsigned int), sizeof(unsigned int) * width));
        for (size_t c = 0; c < channels.size(); ++c)
            frame.insert(
                channels[c].name,
                Imf::DeepSlice(Imf::FLOAT, based(pointers[c].data(), sizeof(float*)),
                               sizeof(float*), sizeof(float*) * width, sizeof(float)));
        return frame;
    }
};

} // namespace

bool write_deep_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    std::string& error)
{
    if (film.deep.empty()) {
        error = "the film holds no deep samples (render with deep output enabled)";
        return false;
    }
    const std::vector<DeepChannel> channels = deep_channels();
    try {
        Imf::DeepScanLineOutputFile file(path.c_str(), deep_header(film, meta, channels));
        DeepBand band;
        for (int y0 = 0; y0 < film.height; y0 += kBandRows) {
            const int rows = std::min(kBandRows, film.height - y0);
            band.fill(film, channels, y0, rows);
            file.setFrameBuffer(band.frame_buffer(channels, film.width, y0));
            file.writePixels(rows);
        }
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    return true;
}

} // namespace gk
