// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Finding layers and channels of an EXR by name, and reading them: the
// lookup that --denoise and --rmslab share, with errors that name the layers
// a file has and the modifier to pass.
#pragma once

#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>

namespace gk {

/// Channel indices of `layer` ("" = unprefixed) named by `suffixes`, or, if
/// the layer has exactly suffixes.size() channels of other names, those in
/// file order. A one-channel lookup also takes `layer` as a channel's full
/// name ("ViewLayer.Combined.A" as a mask). False with a message naming the
/// layers present and `modifier`.
bool find_layer(const OIIO::ImageSpec& spec, const std::string& layer,
                const std::vector<std::string>& suffixes, const std::string& modifier,
                std::vector<int>& channels, std::string& error);

/// Whether any channel of `spec` belongs to `layer`.
bool has_layer(const OIIO::ImageSpec& spec, const std::string& layer);

/// The layer part of a channel name ("" for "R").
std::string layer_of(const std::string& channel);

/// "name.suffix" or just "suffix" for the unprefixed layer.
std::string layer_channel(const std::string& layer, const std::string& suffix);

/// The layers of `spec`, for messages: "(unprefixed R,G,B,A), direct, ...".
std::string layers_present(const OIIO::ImageSpec& spec);

/// Interleaved floats of `channels` (indices, any order) over `roi`.
std::vector<float> read_channels(const OIIO::ImageBuf& buf, OIIO::ROI roi,
                                 const std::vector<int>& channels);

/// read_channels of several sets of channels in one pass over the rows: a
/// frame of many channels is streamed from memory once, not once a set.
std::vector<std::vector<float>>
read_channel_sets(const OIIO::ImageBuf& buf, OIIO::ROI roi,
                  const std::vector<std::vector<int>>& sets);

/// Writes interleaved `data` into `channels` of `buf` over `roi`.
void write_channels(OIIO::ImageBuf& buf, OIIO::ROI roi, const std::vector<int>& channels,
                    const float* data);

/// The pixels of `buf` as one float array (pixel-interleaved, whole data
/// window), when they are held that way; else null. Then channels are
/// copied directly, rows in parallel: get_pixels went through an iterator
/// per pixel and channel (4 % of a 2K --denoise).
float* float_pixels(const OIIO::ImageBuf& buf);

} // namespace gk
