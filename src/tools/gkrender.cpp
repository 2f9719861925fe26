// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkrender: an unbiased volumetric path tracer for OpenVDB media that writes
// the EXR AOVs gkdenoise needs. A thin main over src/render_cli.
#include <cstdio>
#include <memory>

#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>

#include "common/parallel_chunks.h"
#include "render_cli/command_line.h"
#include "render_cli/render_job.h"

using namespace gk::render_cli;

int main(int argc, char** argv)
{
    try {
        bool help = false;
        Options o = parse_command_line({argv + 1, argv + argc}, help);
        if (help) {
            std::fputs(help_text().c_str(), stdout);
            return 0;
        }
        o.threads = gk::usable_threads(o.threads);
        // --threads bounds every pool: TBB's (preprocessing, rendering,
        // guides), and OIIO's and OpenEXR's, which write the outputs.
        std::unique_ptr<tbb::global_control> tbb_threads;
        if (o.threads > 0) {
            tbb_threads = std::make_unique<tbb::global_control>(
                tbb::global_control::max_allowed_parallelism, size_t(o.threads));
            OIIO::attribute("threads", o.threads);
            OIIO::attribute("exr_threads", o.threads);
        }
        return render_all(o);
    } catch (const std::exception& e) { // ours, the scene's and the libraries'
        std::fprintf(stderr, "gkrender: %s\n", e.what());
        return 1;
    }
}
