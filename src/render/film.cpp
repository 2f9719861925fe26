// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "film.h"

namespace gk {

Film::Film(int w, int h, bool keep_deep) : width(w), height(h)
{
    for (const AovLayer& layer : aov_layers())
        plane(layer.id).assign(pixels() * layer.channels.size(), 0.0f);
    if (keep_deep) deep.resize(pixels());
}

} // namespace gk
