// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// How the host's and the plugins' loops are split across threads.
#include <algorithm>
#include <atomic>
#include <cstdint>

#include <catch2/catch.hpp>

#include <OpenImageIO/imageio.h>

#include "common/parallel_chunks.h"
#include "common/window_filter.h"

namespace {

int64_t tasks_of(int64_t count, int64_t chunk)
{
    return (count + chunk - 1) / chunk;
}

} // namespace

TEST_CASE("Loops are split so that every thread gets work at any count", "[parallel]")
{
    // OIIO::parallel_for gave a 400-row loop one task; these must give each
    // thread at least one task whenever there are as many items, and no more
    // than a few tasks a thread, in the host and in the plugins alike.
    for (int threads : {1, 2, 3, 8, 16})
        for (int count = 1; count <= 5000; count += (count < 64 ? 1 : 37)) {
            const int64_t chunk = gk::balanced_chunk(count, threads);
            INFO("count " << count << ", threads " << threads << ", chunk " << chunk);
            REQUIRE(chunk >= 1);
            CHECK(tasks_of(count, chunk) >= std::min(count, threads));
            CHECK(tasks_of(count, chunk) <= 4 * threads);
            CHECK(gkf::balanced_chunk(count, threads) == chunk);
        }
}

TEST_CASE("parallel_chunks runs a 400-row loop as tasks for every thread", "[parallel]")
{
    const int saved = OIIO::get_int_attribute("threads");
    OIIO::attribute("threads", 2);
    std::atomic<int> tasks{0}, rows{0};
    gk::parallel_chunks(0, 400, [&](int64_t begin, int64_t end) {
        ++tasks;
        rows += int(end - begin);
    });
    OIIO::attribute("threads", saved);
    CHECK(rows == 400);
    CHECK(tasks == 8); // four a thread; OIIO::parallel_for made one
}
