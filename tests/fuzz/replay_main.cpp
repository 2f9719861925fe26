// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Runs a fuzz target on the files given, for ctest: the seed corpus and the
// minimised crashers of tests/fuzz/corpus/ replay under the normal build, so
// a fixed crash stays fixed without clang or libFuzzer.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv)
{
    int files = 0;
    for (int i = 1; i < argc; ++i) {
        std::ifstream in(argv[i], std::ios::binary);
        if (!in) {
            std::fprintf(stderr, "replay: cannot read '%s'\n", argv[i]);
            return 1;
        }
        const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
        LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
        ++files;
    }
    std::printf("replay: %d input(s), no crash\n", files);
    return files > 0 ? 0 : 1;
}
