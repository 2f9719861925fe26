// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Shared helpers for the gkdenoise tests: synthetic gkrender-like EXRs, a
// scratch folder, and running the real binaries.
#pragma once

#include <string>

#include <OpenImageIO/imagebuf.h>

namespace gk::test {

/// What make_render() puts in its synthetic render.
struct RenderOptions {
    int width = 16, height = 12;
    float mask         = 1.0f; // constant mask.Y; < 0: a left-to-right ramp 0..1
    int overscan       = 0;    // data window grows by this on every side
    bool with_gradient = true;
    unsigned seed      = 1;
};

/// A flat float image with gkrender's layers (R,G,B,A, direct.*, indirect.*,
/// mask.Y, gradient.X/Y/Z, depth.Z, variance.*), noisy indirect light,
/// beauty = direct + indirect, and oiio:ColorSpace = lin_rec709.
OIIO::ImageBuf make_render(const RenderOptions& options = {});

/// A deep version of make_render's image: two samples per pixel (alpha 0.25
/// in front of an opaque one, Z added) that flatten to `flat`, and an empty
/// column at x = 2.
OIIO::ImageBuf make_deep_render(const OIIO::ImageBuf& flat);

/// A fresh scratch folder per test process; returns path + "/" + name.
std::string scratch(const std::string& name);

/// Writes `image` to `path`, failing the test on error.
void write_image(const OIIO::ImageBuf& image, const std::string& path);

bool file_exists(const std::string& path);

struct RunResult {
    int status = -1;    // exit code
    std::string output; // stdout and stderr together
};

/// Runs a shell command line, capturing its output and exit code.
RunResult run(const std::string& command_line);

/// Runs build/bin/gkdenoise with `arguments` (shell syntax), with the
/// environment assignments `env` (e.g. "GKDENOISE_ISA=x86-64") added.
RunResult gkdenoise(const std::string& arguments, const std::string& env = "");

/// Runs build/bin/gkrender -q with `arguments`.
RunResult gkrender(const std::string& arguments);

/// The path of the shipped OCIO config in the source tree.
std::string shipped_ocio_config();

} // namespace gk::test
