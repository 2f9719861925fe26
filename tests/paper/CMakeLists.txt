# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# A small version of scripts/reproduce-paper (docs/results.md): 64x64 Cloud and
# Smoke, 16 spp against a 256 spp reference, the four filters with the paper's
# section 3 parameters, and the volume denoiser. bash + awk + the two binaries;
# no Python, no network.
set(_paper_work ${CMAKE_CURRENT_BINARY_DIR}/paper_check)
set(_paper_sh ${CMAKE_CURRENT_SOURCE_DIR}/paper_check.sh)

add_test(NAME paper.render
         COMMAND bash ${_paper_sh} render $<TARGET_FILE:gkrender> $<TARGET_FILE:gkdenoise> ${_paper_work})
set_tests_properties(paper.render PROPERTIES FIXTURES_SETUP paper_images TIMEOUT 300)

add_test(NAME paper.filters_lower_rms COMMAND bash ${_paper_sh} lower ${_paper_work})
set_tests_properties(paper.filters_lower_rms PROPERTIES FIXTURES_REQUIRED paper_images)

# On our Cloud at this size the paper's claim does not hold (gradient 2.050
# vs bilateral 2.027 RMS, deterministic seeds; docs/results.md, "The
# ctest-sized check"). Its check expects that failure and nothing else: it
# fails on missing rows, and on the day the claim starts to hold, when
# `known_failure` should be dropped here.
set(_paper_expect_cloud known_failure)
set(_paper_expect_smoke holds)
foreach(scene cloud smoke)
    # Our volume denoiser against the paper's four filters.
    add_test(NAME paper.volume_beats_every_filter.${scene}
             COMMAND bash ${_paper_sh} best ${_paper_work} ${scene})
    set_tests_properties(paper.volume_beats_every_filter.${scene} PROPERTIES FIXTURES_REQUIRED paper_images)
    add_test(NAME paper.gradient_beats_bilateral.${scene}
             COMMAND bash ${_paper_sh} beats ${_paper_work} ${scene} ${_paper_expect_${scene}})
    set_tests_properties(paper.gradient_beats_bilateral.${scene} PROPERTIES FIXTURES_REQUIRED paper_images)
endforeach()
set_tests_properties(paper.gradient_beats_bilateral.cloud PROPERTIES LABELS known_failure)
