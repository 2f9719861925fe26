// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Deep in, deep out: a deep image is denoised flattened, and the change is
// then handed back to each pixel's deep samples, so that compositors can
// still hold the cloud behind and in front of other elements.
#pragma once

#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>

namespace gk {

/// Makes `deep` (a copy of the deep input) flatten to `target` in `channels`
/// (names present in both). Per pixel and channel, every sample is scaled by
/// target / flattened, which keeps each sample's share of the pixel and so
/// the cloud's distribution in depth. Where the flattened value is near 0 or
/// the ratio would be negative, the difference goes to the front sample,
/// which nothing occludes. Sample counts, Z, ZBack and alpha are unchanged;
/// an empty pixel stays empty. `flattened` is the flattened input.
bool redistribute_to_deep(OIIO::ImageBuf& deep, const OIIO::ImageBuf& flattened,
                          const OIIO::ImageBuf& target,
                          const std::vector<std::string>& channels, std::string& error,
                          int nthreads = 0);

} // namespace gk
