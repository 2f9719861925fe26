#include "aov_output.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "common/atomic_output.h"
#include "gk/version.h"

namespace gk {

using namespace OIIO;

namespace {

/// One output layer: where its values come from and how many channels.
struct Layer {
    std::string prefix; // "" for the beauty
    std::vector<std::string> channels;
    bool colour; // half when --half; data stays float
    std::function<float(size_t pixel, int channel)> value;
};

std::vector<Layer> flat_layers(const Film& f)
{
    auto rgb = [](const std::vector<RGB>& v) {
        return [&v](size_t p, int c) { return v[p][c]; };
    };
    return {
        {"",
         {"R", "G", "B", "A"},
         true,
         [&f](size_t p, int c) { return f.rgba[4 * p + c]; }},
        {"direct", {"R", "G", "B"}, true, rgb(f.direct)},
        {"indirect", {"R", "G", "B"}, true, rgb(f.indirect)},
        {"mask", {"Y"}, true, [&f](size_t p, int) { return f.mask[p]; }},
        {"gradient",
         {"X", "Y", "Z"},
         false,
         [&f](size_t p, int c) { return f.gradient[p][c]; }},
        {"depth", {"Z"}, false, [&f](size_t p, int) { return f.depth[p]; }},
        {"variance", {"R", "G", "B"}, false, rgb(f.variance)},
        {"indirect_variance", {"R", "G", "B"}, false, rgb(f.indirect_variance)},
    };
}

void add_metadata(ImageSpec& spec, const OutputMetadata& meta)
{
    spec.attribute("oiio:ColorSpace", "lin_rec709");
    spec.attribute("Software", std::string("gkrender ") + GK_VERSION_STRING);
    spec.attribute("gkrender:version", GK_VERSION_STRING);
    spec.attribute("gkrender:scene", meta.scene);
    spec.attribute("gkrender:spp", meta.spp);
    spec.attribute("gkrender:seed", std::to_string(meta.seed));
    spec.attribute("gkrender:render_time", float(meta.render_seconds));
    spec.attribute("gkrender:background", meta.transparent ? "transparent" : "visible");
}

bool write_image_atomically(const std::string& path, const ImageSpec& spec,
                            const float* pixels, std::string& error)
{
    std::string temp = temporary_sibling(path);
    auto out         = ImageOutput::create(path);
    if (!out) {
        error = geterror();
        return false;
    }
    bool ok =
        out->open(temp, spec) && out->write_image(TypeFloat, pixels) && out->close();
    if (!ok) {
        error = out->geterror();
        discard_temporary(temp);
        return false;
    }
    return commit_temporary(temp, path, error);
}

} // namespace

bool write_flat_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    const FlatOutputOptions& options, std::string& error)
{
    std::vector<Layer> layers = flat_layers(film);
    ImageSpec spec(film.width, film.height, 0, TypeFloat);
    spec.channelnames.clear();
    for (const Layer& layer : layers)
        for (const std::string& c : layer.channels) {
            spec.channelnames.push_back(layer.prefix.empty() ? c
                                                             : layer.prefix + "." + c);
            spec.channelformats.push_back(
                layer.colour && options.half_colour ? TypeHalf : TypeFloat);
        }
    spec.nchannels     = int(spec.channelnames.size());
    spec.alpha_channel = 3;
    spec.z_channel     = -1;
    spec.attribute("compression", options.compression);
    add_metadata(spec, meta);

    size_t npixels = size_t(film.width) * film.height;
    std::vector<float> pixels(npixels * spec.nchannels);
    for (size_t p = 0; p < npixels; ++p) {
        float* dst = &pixels[p * spec.nchannels];
        for (const Layer& layer : layers)
            for (int c = 0; c < int(layer.channels.size()); ++c)
                *dst++ = layer.value(p, c);
    }
    return write_image_atomically(path, spec, pixels.data(), error);
}

bool write_preview_png(const Film& film, const std::string& path, std::string& error)
{
    ImageBuf linear(ImageSpec(film.width, film.height, 4, TypeFloat),
                    const_cast<float*>(film.rgba.data()));
    // OIIO's built-in linear -> sRGB (no OCIO config needed for a preview).
    ImageBuf srgb    = ImageBufAlgo::colorconvert(linear, "linear", "sRGB", true);
    std::string temp = temporary_sibling(path);
    if (srgb.has_error() || !srgb.write(temp, TypeUInt8)) {
        error = srgb.geterror();
        discard_temporary(temp);
        return false;
    }
    return commit_temporary(temp, path, error);
}

} // namespace gk
