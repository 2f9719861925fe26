// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkdenoise: denoises the indirect light of path-traced participating media
// with the paper's gradient kernel. All logic lives in src/cli (gk_cli).
#include "cli/session.h"

int main(int argc, char* argv[])
{
    gk::cli::Session session(std::vector<std::string>(argv, argv + argc));
    return session.run();
}
