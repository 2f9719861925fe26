// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "aov_output.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "gk/version.h"

namespace gk {

using namespace OIIO;

namespace {

void add_metadata(ImageSpec& spec, const OutputMetadata& meta)
{
    spec.attribute("oiio:ColorSpace", "lin_rec709");
    spec.attribute("Software", std::string("gkrender ") + GK_VERSION_STRING);
    spec.attribute("gkrender:version", GK_VERSION_STRING);
    spec.attribute("gkrender:scene", meta.scene);
    spec.attribute("gkrender:spp", meta.spp);
    if (meta.spp_requested > meta.spp)
        spec.attribute("gkrender:spp_requested", meta.spp_requested);
    spec.attribute("gkrender:seed", std::to_string(meta.seed));
    spec.attribute("gkrender:render_time", float(meta.render_seconds));
    spec.attribute("gkrender:background", meta.transparent ? "transparent" : "visible");
    if (meta.frame >= 0) spec.attribute("gkrender:frame", meta.frame);
    if (meta.camera) add_exr_camera(spec, *meta.camera);
    for (const auto& [name, value] : meta.attributes)
        spec.attribute(name, value);
}

bool write_image_file(const std::string& path, const ImageSpec& spec, const float* pixels,
                      std::string& error)
{
    auto out = ImageOutput::create(path);
    if (!out) {
        error = geterror();
        return false;
    }
    if (!(out->open(path, spec) && out->write_image(TypeFloat, pixels) && out->close())) {
        error = out->geterror();
        return false;
    }
    return true;
}

} // namespace

bool write_flat_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    const FlatOutputOptions& options, std::string& error)
{
    ImageSpec spec(film.width, film.height, 0, TypeFloat);
    spec.channelnames.clear();
    std::vector<const AovLayer*> layers;
    for (const AovLayer& layer : aov_layers())
        if ((options.guides || !layer.guide) && (options.motion || !layer.motion) &&
            (!options.noise_free_only || aov_noise_free(layer.id)))
            layers.push_back(&layer);
    for (const AovLayer* layer_ptr : layers)
        for (int c = 0; c < int(layer_ptr->channels.size()); ++c) {
            const AovLayer& layer = *layer_ptr;
            spec.channelnames.push_back(
                aov_channel_name(layer.id, c, options.layer_prefix));
            spec.channelformats.push_back(
                layer.colour && options.half_colour ? TypeHalf : TypeFloat);
        }
    spec.nchannels     = int(spec.channelnames.size());
    spec.alpha_channel = layers.front()->id == Aov::beauty ? 3 : -1;
    spec.z_channel     = -1;
    spec.attribute("compression", options.compression);
    add_metadata(spec, meta);

    const size_t npixels = film.pixels();
    std::vector<float> pixels(npixels * spec.nchannels);
    for (size_t p = 0; p < npixels; ++p) {
        float* dst = &pixels[p * spec.nchannels];
        for (const AovLayer* layer : layers)
            dst = std::copy_n(film.at(layer->id, p), layer->channels.size(), dst);
    }
    return write_image_file(path, spec, pixels.data(), error);
}

bool write_preview_png(const Film& film, const std::string& path, std::string& error)
{
    ImageBuf linear(ImageSpec(film.width, film.height, 4, TypeFloat),
                    const_cast<float*>(film.plane(Aov::beauty).data()));
    // OIIO's built-in linear -> sRGB (no OCIO config needed for a preview).
    ImageBuf srgb = ImageBufAlgo::colorconvert(linear, "linear", "sRGB", true);
    if (srgb.has_error() || !srgb.write(path, TypeUInt8)) {
        error = srgb.geterror();
        return false;
    }
    return true;
}

} // namespace gk
