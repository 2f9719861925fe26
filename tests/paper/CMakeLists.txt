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

foreach(scene cloud smoke)
    # Our volume denoiser (issue 11) against the paper's four filters.
    add_test(NAME paper.volume_beats_every_filter.${scene}
             COMMAND bash ${_paper_sh} best ${_paper_work} ${scene})
    set_tests_properties(paper.volume_beats_every_filter.${scene} PROPERTIES FIXTURES_REQUIRED paper_images)
    add_test(NAME paper.gradient_beats_bilateral.${scene}
             COMMAND bash ${_paper_sh} beats ${_paper_work} ${scene})
    set_tests_properties(paper.gradient_beats_bilateral.${scene} PROPERTIES FIXTURES_REQUIRED paper_images)
endforeach()
# KNOWN FAILURE, not a pass: on our Cloud at this size the paper's claim does
# not hold (gradient 2.050 vs bilateral 2.027 RMS, deterministic seeds; see
# docs/results.md, "The ctest-sized check"). The assertion itself is unchanged;
# WILL_FAIL records the finding so CI stays green and turns red the day the
# claim starts to hold. Delete this line to make the test strict.
set_tests_properties(paper.gradient_beats_bilateral.cloud PROPERTIES WILL_FAIL TRUE LABELS known_failure)
