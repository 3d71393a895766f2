find_package(GTest REQUIRED)
include(GoogleTest)

# safeform_add_test(NAME MODULE SOURCES ...): one GoogleTest binary, labelled with its module.
function(safeform_add_test name module)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE safeform::safeform safeform_test_support GTest::gtest_main
                        safeform_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(safeform_test_support STATIC support/random_problems.cpp)
target_include_directories(safeform_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(safeform_test_support PUBLIC safeform::safeform PRIVATE safeform_warnings)

safeform_add_test(core_test core core/angles_test.cpp core/random_test.cpp core/parallel_test.cpp)
safeform_add_test(geometry_test geometry geometry/polygon_test.cpp geometry/signed_distance_test.cpp
                  geometry/neighbor_grid_test.cpp
                  geometry/raycast_test.cpp geometry/convex_hull_test.cpp
                  geometry/lattice_index_test.cpp)
target_link_libraries(geometry_test PRIVATE Boost::headers)
safeform_add_test(qp_test qp qp/dense_qp_test.cpp qp/brute_force_test.cpp qp/planar_qp_test.cpp)
safeform_add_test(qp_allocation_test qp qp/no_allocation_test.cpp support/counting_new.cpp)
# support/counting_new.cpp replaces operator new/delete with malloc/free; once inlined, GCC 12
# pairs them as a mismatch (a false positive).
set_source_files_properties(support/counting_new.cpp PROPERTIES COMPILE_OPTIONS
                            -Wno-mismatched-new-delete)

safeform_add_test(barrier_test barrier barrier/barrier_test.cpp)
safeform_add_test(planning_test planning planning/grid_search_test.cpp)
safeform_add_test(perception_test perception perception/lidar_test.cpp perception/clustering_test.cpp
                  perception/tracker_test.cpp)
safeform_add_test(behavior_test behavior behavior/sequence_test.cpp behavior/fallback_test.cpp
                  behavior/reactive_sequence_test.cpp behavior/reactive_fallback_test.cpp
                  behavior/sequence_with_memory_test.cpp behavior/inverter_test.cpp
                  behavior/force_success_test.cpp behavior/force_failure_test.cpp
                  behavior/leaves_test.cpp behavior/xml_loader_test.cpp)
target_link_libraries(behavior_test PRIVATE GTest::gmock)
safeform_add_test(control_test control control/distributed_cbf_test.cpp control/composed_test.cpp
                  control/rigid_elastic_test.cpp control/distributed_mpc_test.cpp)
target_link_libraries(control_test PRIVATE GTest::gmock)
safeform_add_test(comm_test comm comm/network_test.cpp)
safeform_add_test(sim_test sim sim/world_test.cpp sim/simulation_test.cpp sim/guidance_test.cpp)
target_compile_definitions(sim_test PRIVATE SAFEFORM_TREE_DIR="${PROJECT_SOURCE_DIR}/trees")
safeform_add_test(sim_allocation_test sim sim/step_allocation_test.cpp support/counting_new.cpp)
safeform_add_test(metrics_test metrics metrics/metrics_test.cpp)
safeform_add_test(scenario_test scenario scenario/scenario_test.cpp)
target_compile_definitions(scenario_test PRIVATE
                           SAFEFORM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

find_package(SQLite3 REQUIRED)
safeform_add_test(campaign_test campaign campaign/campaign_test.cpp)
target_link_libraries(campaign_test PRIVATE SQLite::SQLite3 fmt::fmt)

add_test(NAME layering COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layering)
set_tests_properties(layering PROPERTIES LABELS meta)
if(SAFEFORM_BUILD_APPS)
  add_test(NAME cli_demo COMMAND safeform_cli demo)
  set_tests_properties(cli_demo PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "status solved")
  add_test(NAME cli_run_narrow_passage
           COMMAND safeform_cli run ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml
                   --out ${CMAKE_CURRENT_BINARY_DIR}/cli_run --trace 0)
  set_tests_properties(cli_run_narrow_passage PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "narrow_passage / composed.*collisions 0, qp_fallbacks")
  add_test(NAME cli_table1_baselines
           COMMAND safeform_cli table1 --controllers rigid_elastic,distributed_cbf --jobs 2
                   --scenarios ${PROJECT_SOURCE_DIR}/scenarios --out ${CMAKE_CURRENT_BINARY_DIR}/cli_table1)
  set_tests_properties(cli_table1_baselines PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "O=2, N=20 \\| Rigid/Elastic CBF-QP \\[4\\]")
  add_test(NAME cli_table1_unknown_controller COMMAND safeform_cli table1 --controllers nope
                   --out ${CMAKE_CURRENT_BINARY_DIR}/cli_table1_bad)
  set_tests_properties(cli_table1_unknown_controller PROPERTIES LABELS cli WILL_FAIL TRUE)
  # A start moved by --start-jitter is checked again: overlapping footprints are an error (exit 2).
  add_test(NAME cli_start_jitter_rechecks_starts
           COMMAND safeform_cli run ${PROJECT_SOURCE_DIR}/scenarios/table1_o2_n20.yaml
                   --start-jitter 0.5 --steps 5 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_jitter)
  set_tests_properties(cli_start_jitter_rechecks_starts PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "--start-jitter 0.5 m \\(seed 1\\): robot [0-9]+ starts .* overlap")
  # A campaign folder left by an older build has another table layout: start from none.
  add_test(NAME cli_campaign_clean
           COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/cli_campaign)
  set_tests_properties(cli_campaign_clean PROPERTIES LABELS cli FIXTURES_SETUP cli_campaign_dir)
  add_test(NAME cli_campaign_small
           COMMAND safeform_cli campaign --runs 11 --jobs 2 --fail-on-contact
                   --out ${CMAKE_CURRENT_BINARY_DIR}/cli_campaign)
  set_tests_properties(cli_campaign_small PROPERTIES LABELS cli FIXTURES_REQUIRED cli_campaign_dir
                       PASS_REGULAR_EXPRESSION "11 runs \\(11 scenes from seed 1\\), 0 with a contact")
  add_test(NAME cli_tree COMMAND safeform_cli tree ${PROJECT_SOURCE_DIR}/trees/formation.xml)
  set_tests_properties(cli_tree PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "valid: 1 tree.*IsObstacleTooClose \"ObstacleTooClose\\?\"")
  add_test(NAME cli_tree_models COMMAND safeform_cli tree --models)
  set_tests_properties(cli_tree_models PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "<Condition ID=\"IsObstacleTooClose\">")
  add_test(NAME cli_tree_malformed COMMAND safeform_cli tree ${PROJECT_SOURCE_DIR}/CMakeLists.txt)
  set_tests_properties(cli_tree_malformed PROPERTIES LABELS cli WILL_FAIL TRUE)
  add_test(NAME cli_validate COMMAND safeform_cli validate
                                     ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml)
  set_tests_properties(cli_validate PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION ": valid: ")
  add_test(NAME cli_run_start_jitter
           COMMAND safeform_cli run ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml --steps 50
                   --start-jitter 0.01 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_jitter)
  set_tests_properties(cli_run_start_jitter PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "perception \\(scan and estimation\\) per robot-step")
  add_test(NAME cli_run_negative_start_jitter
           COMMAND safeform_cli run ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml
                   --start-jitter -0.01 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_jitter_bad)
  set_tests_properties(cli_run_negative_start_jitter PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "--start-jitter must be a distance in \\[0, 1000\\] m")
  add_test(NAME robustness_script
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/robustness --seeds 1 --jitter-draws 1 --jobs 1
                   --scenarios ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml
                   --bin $<TARGET_FILE:safeform_cli> --out ${CMAKE_CURRENT_BINARY_DIR}/robustness)
  set_tests_properties(robustness_script PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "robustness: oracle, starts jittered by up to ±0.01 m, draws 1-1: 0 of 1 runs")
  safeform_add_test(dds_link_test comm cli/dds_link_test.cpp)
  target_link_libraries(dds_link_test PRIVATE safeform_app)
  # One process per robot over Cyclone DDS; a domain of its own so that no other test hears it.
  add_test(NAME cli_launch
           COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/launch $<TARGET_FILE:safeform_cli>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_launch 77)
  set_tests_properties(cli_launch PROPERTIES LABELS cli TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "launch: all cases passed")
  add_test(NAME cli_exit_codes
           COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/exit-codes $<TARGET_FILE:safeform_cli>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_exit_codes)
  set_tests_properties(cli_exit_codes PROPERTIES LABELS cli
                       PASS_REGULAR_EXPRESSION "exit-codes: all cases passed")
  add_test(NAME cli_unknown_controller
           COMMAND safeform_cli run ${PROJECT_SOURCE_DIR}/scenarios/narrow_passage.yaml
                   --controller nope --out ${CMAKE_CURRENT_BINARY_DIR}/cli_unknown)
  set_tests_properties(cli_unknown_controller PROPERTIES LABELS cli WILL_FAIL TRUE)
endif()
