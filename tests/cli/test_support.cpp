// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "test_support.h"

#include <cstdio>
#include <filesystem>
#include <random>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <OpenImageIO/strutil.h>

namespace gk::test {

using namespace OIIO;

ImageBuf make_render(const RenderOptions& o)
{
    ImageSpec spec(o.width + 2 * o.overscan, o.height + 2 * o.overscan, 0, TypeFloat);
    spec.channelnames = {"R",          "G",          "B",        "A",
                         "direct.R",   "direct.G",   "direct.B", "indirect.R",
                         "indirect.G", "indirect.B", "mask.Y",   "gradient.X",
                         "gradient.Y", "gradient.Z", "depth.Z",  "variance.R",
                         "variance.G", "variance.B"};
    if (!o.with_gradient)
        spec.channelnames.erase(spec.channelnames.begin() + 11,
                                spec.channelnames.begin() + 14);
    spec.nchannels     = int(spec.channelnames.size());
    spec.alpha_channel = 3;
    spec.x             = -o.overscan;
    spec.y             = -o.overscan;
    spec.full_x        = 0;
    spec.full_y        = 0;
    spec.full_width    = o.width;
    spec.full_height   = o.height;
    spec.attribute("oiio:ColorSpace", "lin_rec709");
    spec.attribute("gkrender:spp", 16);
    ImageBuf buf(spec);
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<float> noise(0.5f, 1.5f);
    const int n = spec.nchannels;
    std::vector<float> px(n);
    for (ImageBuf::Iterator<float> it(buf); !it.done(); ++it) {
        float u = float(it.x() - spec.x) / float(spec.width - 1);
        // A step edge in the indirect light, with multiplicative noise.
        float level     = u < 0.5f ? 0.2f : 0.8f;
        float direct[3] = {0.1f, 0.2f, 0.3f};
        float indirect[3];
        for (int c = 0; c < 3; ++c)
            indirect[c] = level * (0.6f + 0.2f * c) * noise(rng);
        float theta       = 0.4f * it.y();
        float gradient[3] = {2 * std::cos(theta), 2 * std::sin(theta), 0.0f}; // not unit
        std::vector<float> values = {direct[0] + indirect[0],
                                     direct[1] + indirect[1],
                                     direct[2] + indirect[2],
                                     1.0f,
                                     direct[0],
                                     direct[1],
                                     direct[2],
                                     indirect[0],
                                     indirect[1],
                                     indirect[2],
                                     o.mask < 0 ? u : o.mask};
        if (o.with_gradient) values.insert(values.end(), gradient, gradient + 3);
        values.insert(values.end(), {5.0f + u, 0.01f, 0.02f, 0.03f});
        for (int c = 0; c < n; ++c)
            it[c] = values[c];
    }
    return buf;
}

// Two samples per pixel (a thin front one, an opaque back one) splitting
// each channel of a flat render, and a column of empty pixels.
ImageBuf make_deep_render(const ImageBuf& flat)
{
    ImageSpec spec = flat.spec();
    spec.channelnames.push_back("Z");
    spec.nchannels = int(spec.channelnames.size());
    spec.z_channel = spec.nchannels - 1;
    spec.deep      = true;
    ImageBuf deep(spec);
    std::vector<float> px(flat.nchannels());
    const int alpha = flat.spec().channelindex("A");
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            if (x == 2) continue; // empty
            deep.set_deep_samples(x, y, 0, 2);
            flat.getpixel(x, y, px.data());
            // front alpha 0.25 passes 0.75 of the back: front + 0.75 * back.
            for (int c = 0; c < flat.nchannels(); ++c) {
                const bool colour = c != alpha && c < 10; // R,G,B, direct, indirect
                deep.set_deep_value(x, y, 0, c, 0, colour ? 0.4f * px[c] : px[c]);
                deep.set_deep_value(x, y, 0, c, 1, colour ? 0.6f * px[c] / 0.75f : px[c]);
            }
            deep.set_deep_value(x, y, 0, alpha, 0, 0.25f);
            deep.set_deep_value(x, y, 0, alpha, 1, 1.0f);
            deep.set_deep_value(x, y, 0, spec.z_channel, 0, 1.0f + 0.1f * x);
            deep.set_deep_value(x, y, 0, spec.z_channel, 1, 2.0f + 0.1f * y);
        }
    return deep;
}

std::string scratch(const std::string& name)
{
    static const std::string dir = [] {
        auto path = std::filesystem::temp_directory_path() /
                    ("gkdenoise-tests-" + std::to_string(::getpid()));
        std::filesystem::create_directories(path);
        return path.string();
    }();
    return dir + "/" + name;
}

void write_image(const ImageBuf& image, const std::string& path)
{
    INFO(image.geterror());
    REQUIRE(image.write(path));
}

bool file_exists(const std::string& path)
{
    return std::filesystem::exists(path);
}

RunResult run(const std::string& command_line)
{
    RunResult result;
    FILE* pipe = ::popen((command_line + " 2>&1").c_str(), "r");
    REQUIRE(pipe != nullptr);
    char chunk[4096];
    while (size_t n = std::fread(chunk, 1, sizeof chunk, pipe))
        result.output.append(chunk, n);
    int status    = ::pclose(pipe);
    result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return result;
}

RunResult gkdenoise(const std::string& arguments, const std::string& env)
{
    // The environment must not pick the config.
    return run(std::string("env -u OCIO ") + env + " " + GK_GKDENOISE_BIN + " " +
               arguments);
}

RunResult gkrender(const std::string& arguments)
{
    return run(std::string(GK_GKRENDER_BIN) + " -q " + arguments);
}

std::string shipped_ocio_config()
{
    return GK_SHIPPED_OCIO;
}

} // namespace gk::test
