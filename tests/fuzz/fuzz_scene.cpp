// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// libFuzzer target: the scene-file loader, from JSON text to a validated
// scene description. Bad input must be a SceneError, nothing else.
#include <cstddef>
#include <cstdint>
#include <string>

#include "render/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        gk::parse_scene(text, "fuzz.json");
    } catch (const gk::SceneError&) {
    }
    return 0;
}
