# scripts/reproduce-paper --quick end to end: every figure and every table row (issue: reproduce
# the paper). About a minute on 2 cores, so it runs in the default suite and keeps the scripts alive.
set(quick_out ${CMAKE_CURRENT_BINARY_DIR}/paper-quick)
add_test(NAME reproduce_paper_quick
         COMMAND ${CMAKE_COMMAND} -E env TETHER_BIN=$<TARGET_FILE:tether> TETHER_QUICK_OUT=${quick_out}
                 ${PROJECT_SOURCE_DIR}/scripts/reproduce-paper --quick
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME reproduce_paper_outputs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_reproduction.py ${quick_out})
# Label "reproduction" (with the atlas below): end-to-end runs of dozens of full-model integrations,
# which the asan-full preset leaves out, since the sanitizers make the full model 10-20× slower
# (one two-orbit simulate took over 4 min there) and the units they drive are tested there alone.
set_tests_properties(reproduce_paper_quick PROPERTIES LABELS "fast;reproduction" FIXTURES_SETUP paper_quick TIMEOUT 900)
set_tests_properties(reproduce_paper_outputs PROPERTIES LABELS "fast;reproduction" FIXTURES_REQUIRED paper_quick)

# The full run, every case at the paper's length (92 s on 2 cores when results/REPRODUCTION.md
# was last generated): the slow validation test (ctest --preset release-slow, scripts/test --slow).
set(full_out ${CMAKE_CURRENT_BINARY_DIR}/paper-full)
add_test(NAME reproduce_paper_full
         COMMAND ${CMAKE_COMMAND} -E env TETHER_BIN=$<TARGET_FILE:tether> TETHER_PAPER_OUT=${full_out}
                 ${PROJECT_SOURCE_DIR}/scripts/reproduce-paper
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME reproduce_paper_full_outputs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_reproduction.py ${full_out})
set_tests_properties(reproduce_paper_full PROPERTIES LABELS slow FIXTURES_SETUP paper_full TIMEOUT 3600)
set_tests_properties(reproduce_paper_full_outputs PROPERTIES LABELS slow FIXTURES_REQUIRED paper_full)

# scripts/atlas --quick: the three atlases on a 4 x 3 grid over 20 orbits (the full model's
# over 2; 8 s in all), then their files and figures.
set(atlas_out ${CMAKE_CURRENT_BINARY_DIR}/atlas-quick)
add_test(NAME atlas_quick
         COMMAND ${CMAKE_COMMAND} -E env TETHER_BIN=$<TARGET_FILE:tether> TETHER_ATLAS_OUT=${atlas_out}
                 ${PROJECT_SOURCE_DIR}/scripts/atlas --quick
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME atlas_quick_outputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_atlas.py ${atlas_out})
set_tests_properties(atlas_quick PROPERTIES LABELS "fast;reproduction" FIXTURES_SETUP atlas_quick TIMEOUT 600)
set_tests_properties(atlas_quick_outputs PROPERTIES LABELS "fast;reproduction" FIXTURES_REQUIRED atlas_quick)
