find_package(GTest REQUIRED)
include(GoogleTest)

# ctest labels (every test has one; `ctest -L unit`, `-LE e2e`):
#   unit     gtest binaries of the layers (core, robot, io, cells, perception, placing, control, planning, ik)
#   sim      gtest binaries that step the MuJoCo world (test_sim; test_app builds cells from scenarios and runs them)
#   fuzz     the fuzz targets' committed corpora replayed (fuzz.*)
#   cli      the CLI contract scripts in tests/cli (cli.*): outputs, exit codes, compare, a SIGKILLed run's log
#   e2e      scenario runs of the cells (scenario.*) and the MCAP interop checks with the Foxglove npm readers
#            (io.mcap_interop*: node packages, no code of ours beyond what test_io covers)
#   browser  the run report in headless Chromium (report.browser)
#   campaign the scenario runs beyond three per cell: not in the release test preset (scripts/campaign.sh runs them)
# The asan preset runs unit, sim, fuzz and cli (CMakePresets.json); e2e and browser run in the Release build only,
# and under CELLMATE_SANITIZE they are not even defined (nor is what only they need built).
# COST: ctest -j starts the costliest tests first. ctest learns the costs only from a previous run
# (Testing/Temporary/CTestCostData.txt), so the long tests of a fresh clone carry an explicit COST from the table
# below: their seconds at -j2 on the 2-core machine, Release. Other tests cost 0 and run after them. Names that
# no longer exist are ignored; gtest cases (discovered when ctest runs) get theirs from a file ctest includes
# after the discovered tests.
set(CELLMATE_TEST_COSTS
  # measured for issue 18 (ctest -j2, Release, a busy machine: the order matters, not the seconds)
  scenario.box_filling_layer 236
  scenario.box_filling_fill_boxes 420
  scenario.box_filling_other_boxes 150
  scenario.box_filling_faults 137
  scenario.box_filling_set_aside 133
  scenario.box_filling_resume 125
  scenario.box_filling_moved 110
  scenario.box_filling_fig10 109
  scenario.box_reorganize_short 104
  scenario.box_filling_slip 104
  scenario.box_filling_short 140
  scenario.box_filling_snatched 82
  scenario.rzeppa 60
  report.browser 59
  scenario.box_filling_stiff_short 54
  CellFactory.BoxFillingStepAllocatesNothingOverARun 53
  scenario.box_filling_overload 48
  scenario.occlusion_pick_slip 47
  cli.ik 38
  scenario.occlusion_pick_short 36
  OcclusionPick.StepAllocatesNothingOverARunWithAViewChange 32
  scenario.occlusion_pick_operator 32
  OcclusionPick.StepAllocatesNothingThroughOperatorStopsAndReplans 23
  cli.contract 19
  OcclusionPick.OperatorStopHasNoJumpInTheCommand 10
  io.mcap_interop 7
  cli.kill9_mcap 7
  io.mcap_interop_episode 6
  NumericIk.ReachesRandomPosesOfEveryBuiltinRobot 6
  cli.compare 4
)
function(cellmate_apply_test_costs)
  set(discovered "")
  list(LENGTH CELLMATE_TEST_COSTS n)
  math(EXPR last "${n} - 1")
  foreach(i RANGE 0 ${last} 2)
    math(EXPR j "${i} + 1")
    list(GET CELLMATE_TEST_COSTS ${i} test)
    list(GET CELLMATE_TEST_COSTS ${j} cost)
    if(TEST ${test})
      set_tests_properties(${test} PROPERTIES COST ${cost})
    else()
      string(APPEND discovered "set_tests_properties([=[${test}]=] PROPERTIES COST ${cost})\n")
    endif()
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/test_costs.cmake "${discovered}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/test_costs.cmake)
endfunction()
# Deferred to the end of this file, so that it sees every test whatever the order they are added in.
cmake_language(DEFER CALL cellmate_apply_test_costs)

# cellmate_test(NAME SOURCES ... DEPS ... [LABEL unit|sim]): a gtest binary, its cases discovered when ctest runs.
# CELLMATE_TEST_PCH: the test binaries share one precompiled header (GoogleTest, Eigen and the standard headers
# every test includes): measured in docs/testing.md, Decisions.
option(CELLMATE_TEST_PCH "Precompile the headers every test includes (one PCH shared by the test binaries)" ON)
set(CELLMATE_TEST_PCH_HEADERS <gtest/gtest.h> <Eigen/Dense> <Eigen/Geometry> <algorithm> <cmath> <string> <vector>
                              <limits> <cstdio>)
function(cellmate_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;DEPS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main cellmate_warnings)
  cellmate_unity(${name})  # asan preset: one translation unit (cmake/cellmateUnity.cmake)
  if(CELLMATE_TEST_PCH)
    get_property(pch_owner GLOBAL PROPERTY CELLMATE_TEST_PCH_OWNER)
    if(pch_owner)
      target_precompile_headers(${name} REUSE_FROM ${pch_owner})
    else()
      target_precompile_headers(${name} PRIVATE ${CELLMATE_TEST_PCH_HEADERS})
      set_property(GLOBAL PROPERTY CELLMATE_TEST_PCH_OWNER ${name})
    endif()
  endif()
  # PRE_TEST: list the cases when ctest runs, not at build time (keeps sanitizer builds quick).
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL})
endfunction()

cellmate_test(test_core
  SOURCES core/test_se3.cpp core/test_polynomial.cpp core/test_misc.cpp core/test_geometry.cpp
  DEPS cellmate::core)
cellmate_test(test_robot
  SOURCES robot/test_model.cpp robot/test_kinematics.cpp robot/test_dynamics.cpp robot/test_builtin_data.cpp
          robot/test_urdf.cpp
  DEPS cellmate::robot)
target_compile_definitions(test_robot PRIVATE CELLMATE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# Layers added later glob their tests.
file(GLOB CELLMATE_IO_TESTS CONFIGURE_DEPENDS io/*.cpp)
if(CELLMATE_IO_TESTS AND TARGET cellmate_io)
  cellmate_test(test_io SOURCES ${CELLMATE_IO_TESTS} DEPS cellmate::io)
  target_compile_definitions(test_io PRIVATE CELLMATE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
endif()
file(GLOB CELLMATE_SIM_TESTS CONFIGURE_DEPENDS sim/*.cpp)
if(CELLMATE_SIM_TESTS AND TARGET cellmate_sim)
  # alloc_counter: the cameras' render() makes no allocation per frame (test_raster.cpp).
  cellmate_test(test_sim SOURCES ${CELLMATE_SIM_TESTS} support/alloc_counter.cpp DEPS cellmate::sim cellmate::cells ${CELLMATE_ALGORITHM_LAYERS}
                                                       apriltag::apriltag LABEL sim)
endif()

# Its own binary: it replaces the global operator new to count allocations.
cellmate_test(test_robot_noalloc SOURCES robot/test_noalloc.cpp support/alloc_counter.cpp DEPS cellmate::robot)
# Cells' step() under the same allocation counter.
file(GLOB CELLMATE_CELLS_TESTS CONFIGURE_DEPENDS cells/*.cpp)
if(CELLMATE_CELLS_TESTS AND TARGET cellmate_cells)
  # The cells' transitions (issue 18 §3) on synthetic inputs, no simulator: each builds its cell from a shipped
  # scenario (cellmate::io); the box-filling rig draws the conveyor marker with OpenCV.
  cellmate_test(test_cells SOURCES ${CELLMATE_CELLS_TESTS} support/alloc_counter.cpp
                DEPS cellmate::cells cellmate::io ${OpenCV_LIBS})
  target_compile_definitions(test_cells PRIVATE CELLMATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Algorithm layers: one test binary each, under the allocation counter (their step()/update() paths are
# tested to make no heap allocation).
foreach(layer IN ITEMS perception placing control planning ik safety)
  file(GLOB CELLMATE_${layer}_TESTS CONFIGURE_DEPENDS ${layer}/*.cpp)
  if(CELLMATE_${layer}_TESTS AND TARGET cellmate_${layer})
    cellmate_test(test_${layer} SOURCES ${CELLMATE_${layer}_TESTS} support/alloc_counter.cpp DEPS cellmate::${layer})
    target_compile_definitions(test_${layer} PRIVATE CELLMATE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  endif()
endforeach()

# The CLI contract: outputs and exit codes of the real executable.
add_test(NAME cli.contract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:cellmate>)
add_test(NAME cli.ik COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/ik_test.sh $<TARGET_FILE:cellmate>)
# `cellmate params` (docs/params/ current) and check's refusals of misconfigured scenarios.
add_test(NAME cli.params COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/params_test.sh $<TARGET_FILE:cellmate>
                                 ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.contract cli.ik cli.params PROPERTIES LABELS cli)

# The fuzz target's committed corpus, replayed as a regression test (scripts/fuzz.sh does real fuzzing).
add_executable(fuzz_urdf_replay fuzz/fuzz_urdf.cpp fuzz/replay_main.cpp)
target_link_libraries(fuzz_urdf_replay PRIVATE cellmate::robot cellmate_warnings)
add_test(NAME fuzz.urdf_corpus COMMAND fuzz_urdf_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/urdf)
set_tests_properties(fuzz.urdf_corpus PROPERTIES LABELS fuzz ENVIRONMENT
                     "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/lsan.supp")

# The scenario loader's corpus (scripts/fuzz_scenario.sh does real fuzzing).
if(TARGET cellmate_io)
  add_executable(fuzz_scenario_replay fuzz/fuzz_scenario.cpp fuzz/replay_main.cpp)
  target_link_libraries(fuzz_scenario_replay PRIVATE cellmate::io cellmate_warnings)
  add_test(NAME fuzz.scenario_corpus COMMAND fuzz_scenario_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/scenario)
  set_tests_properties(fuzz.scenario_corpus PROPERTIES LABELS fuzz ENVIRONMENT
                       "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/lsan.supp")
endif()

# MCAP interop: a file written by cellmate::io decoded by the Foxglove npm libraries (@mcap/core,
# @foxglove/rosmsg2-serialization); run.sh installs them with `npm ci` into the build directory.
if(TARGET cellmate_io AND NOT CELLMATE_SANITIZE)
  add_executable(mcap_write_sample io/mcap_interop/write_sample.cpp)
  target_link_libraries(mcap_write_sample PRIVATE cellmate::io nlohmann_json::nlohmann_json cellmate_warnings)
  add_test(NAME io.mcap_interop
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/io/mcap_interop/run.sh $<TARGET_FILE:mcap_write_sample>
                   ${CMAKE_CURRENT_BINARY_DIR}/mcap_interop)
  set_tests_properties(io.mcap_interop PROPERTIES LABELS e2e)
endif()

# The ROS 2 conventions of real episode logs (frames in the /tf tree at their stamps, /tf_static and
# /robot_description latched, QoS metadata, CameraInfo beside every image, encodings, /rosout, /clock, one schema per
# type), decoded with the npm readers only: 5 s of box_filling and of the demo (check_conventions.mjs).
if(TARGET cellmate_io AND NOT CELLMATE_SANITIZE)
  add_test(NAME io.mcap_conventions
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/io/mcap_interop/run.sh $<TARGET_FILE:mcap_write_sample>
                   ${CMAKE_CURRENT_BINARY_DIR}/mcap_conventions --conventions $<TARGET_FILE:cellmate>
                   ${PROJECT_SOURCE_DIR}/scenarios/box_filling.yaml ${PROJECT_SOURCE_DIR}/scenarios/demo.yaml)
  set_tests_properties(io.mcap_conventions PROPERTIES TIMEOUT 600 LABELS e2e)
endif()

# The run report in a real browser: a short demo run's report.html (and the one `cellmate report` remakes),
# and an 11 s box_filling run's (placing iterations, --compare with the demo run), opened in Debian's headless
# Chromium by playwright-core (npm ci into the build directory).
if(TARGET cellmate_io AND CELLMATE_REPORT_FRONTEND AND NOT CELLMATE_SANITIZE)
  add_test(NAME report.browser
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report/run.sh $<TARGET_FILE:cellmate>
                   ${CMAKE_SOURCE_DIR}/scenarios/demo.yaml ${CMAKE_CURRENT_BINARY_DIR}/report_browser
                   ${CMAKE_SOURCE_DIR}/scenarios/box_filling.yaml ${CMAKE_SOURCE_DIR}/scenarios/rzeppa.yaml)
  set_tests_properties(report.browser PROPERTIES TIMEOUT 600 LABELS browser)
endif()

# The report's peak memory independent of the run's length (issue 19 §3): `cellmate report` on synthetic 300 s and
# 3000 s logs (written by report_synthetic_log, which also measures the child's peak RSS).
if(TARGET cellmate_io AND NOT CELLMATE_SANITIZE)
  add_executable(report_synthetic_log report/synthetic_log.cpp)
  target_link_libraries(report_synthetic_log PRIVATE cellmate::io cellmate_warnings)
  add_test(NAME report.memory
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report/memory_test.sh $<TARGET_FILE:cellmate>
                   $<TARGET_FILE:report_synthetic_log> ${CMAKE_CURRENT_BINARY_DIR}/report_memory)
  set_tests_properties(report.memory PROPERTIES TIMEOUT 600 LABELS e2e)
endif()

# `cellmate compare` and `cellmate report --compare` (tables of runs' outcomes), bad input included.
add_test(NAME cli.compare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/compare_test.sh $<TARGET_FILE:cellmate>
                                  ${PROJECT_SOURCE_DIR}/scenarios/demo.yaml)
set_tests_properties(cli.compare PROPERTIES TIMEOUT 300 LABELS cli)

# Crash safety of a real run's episode log: `cellmate run` killed with SIGKILL, then `cellmate log` must read
# every message of every complete chunk (counted independently by the script).
add_test(NAME cli.kill9_mcap COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill9_test.sh $<TARGET_FILE:cellmate>
                                     ${PROJECT_SOURCE_DIR}/scenarios/demo.yaml)
set_tests_properties(cli.kill9_mcap PROPERTIES TIMEOUT 400 LABELS cli)

# A real episode log (demo cell, cameras included) through @mcap/core's indexed reader, compared with
# `cellmate log --topic` output; its own npm workdir so that it can run beside io.mcap_interop.
if(TARGET cellmate_io AND NOT CELLMATE_SANITIZE)
  add_test(NAME io.mcap_interop_episode
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/io/mcap_interop/run.sh $<TARGET_FILE:mcap_write_sample>
                   ${CMAKE_CURRENT_BINARY_DIR}/mcap_interop_episode $<TARGET_FILE:cellmate>
                   ${PROJECT_SOURCE_DIR}/scenarios/demo.yaml)
  set_tests_properties(io.mcap_interop_episode PROPERTIES LABELS e2e)
endif()

# A scenario test: bash cells/SCRIPT <cellmate> <repo root> <workdir = build/tests/NAME> [ARGN...], ctest name
# scenario.NAME. Release builds only — under the sanitizers a run takes several minutes and the other tests already
# cover its code.
# At most three per cell run in CI (label e2e); the others are the campaign (label campaign, scripts/campaign.sh),
# not in the release test preset. What they check in the simulator the cells' transition tests check in
# milliseconds on synthetic inputs (tests/cells/test_box_filling_cell.cpp: pause and resume, yield, overload
# back-off, set-aside, slip, empty grasp, hold of a full box and its end, stale and missing inputs;
# test_occlusion_pick_cell.cpp: drop and re-pick, operator stop and replan, no view or path left, bad joints).
# Not covered outside the campaign: the new layer, the moved box, reorganize mode end to end, Fig. 10's pair.
function(cellmate_scenario_test name script)
  cmake_parse_arguments(S "CAMPAIGN" "" "" ${ARGN})
  add_test(NAME scenario.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cells/${script} $<TARGET_FILE:cellmate> ${CMAKE_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/${name} ${S_UNPARSED_ARGUMENTS})
  set(label e2e)
  if(S_CAMPAIGN)
    set(label campaign)
  endif()
  set_tests_properties(scenario.${name} PROPERTIES TIMEOUT 900 LABELS ${label})
endfunction()

# Seed 000's cell, shortened (50 s simulated, ~1.5 min; the perceived co-worker slows the first cycle): items placed,
# none lost, the co-worker perceived.
if(NOT CELLMATE_SANITIZE)
  cellmate_scenario_test(box_filling_short box_filling_scenario.sh)
  cellmate_scenario_test(box_filling_stiff_short box_filling_scenario.sh box_filling_stiff CAMPAIGN)
  # The grasp_slip fault while carrying: the drop is reported and the next shell placed (36 s).
  cellmate_scenario_test(box_filling_slip box_filling_slip.sh CAMPAIGN)
  # Seed 000 Fig. 10: one place into a pocket with a 15 mm goal error, adaptive against stiff (two 26 s runs).
  cellmate_scenario_test(box_filling_fig10 box_filling_fig10.sh CAMPAIGN)
  # Seed 000 §3.5's fault reactions: cameras black / frozen, wrench stale in the box (two runs, 36 s and 30 s).
  cellmate_scenario_test(box_filling_faults box_filling_faults.sh)
  # The box moved and turned by the co-worker before the first place is followed (45 s).
  cellmate_scenario_test(box_filling_moved box_filling_moved.sh CAMPAIGN)
  # The co-worker takes the shell the arm is about to grasp: the empty grasp is reported, no endless retries (40 s).
  cellmate_scenario_test(box_filling_snatched box_filling_snatched.sh CAMPAIGN)
  # A full box: the co-worker takes two far-row shells out; the hold ends by itself and the space is filled (45 s).
  cellmate_scenario_test(box_filling_resume box_filling_resume.sh)
  # A full first layer; the co-worker lays a sheet over it: the new layer is seen, the hold ends, a shell is put on it.
  cellmate_scenario_test(box_filling_layer box_filling_layer.sh CAMPAIGN)
  # The overload abort in the slide (abort_force lowered to 5 N): back off, plan again, the shell still held (26 s).
  cellmate_scenario_test(box_filling_overload box_filling_overload.sh CAMPAIGN)
  # Giving up a held shell (abort_force 5 N, max_retries 1): put down on the set_aside spot on the bench (45 s).
  cellmate_scenario_test(box_filling_set_aside box_filling_set_aside.sh CAMPAIGN)
  # Two boxes the cell was not written for: measured from depth, the first shell in the corner (issue 20 §1).
  cellmate_scenario_test(box_filling_other_boxes box_filling_other_boxes.sh CAMPAIGN)
  # Other boxes filled by the robot alone, the camera calibrated exactly (issue 20 §1, 3 × ≤ 240 s).
  cellmate_scenario_test(box_filling_fill_boxes box_filling_fill_boxes.sh CAMPAIGN)
  # Alg. 2's pick from the box (15 s).
  cellmate_scenario_test(box_reorganize_short box_reorganize_scenario.sh CAMPAIGN)
endif()

# Seed 001 P01's cell: three robots carry a load past an operator (scaling, impedance, return; ~8 s).
if(NOT CELLMATE_SANITIZE)
  cellmate_scenario_test(team_carry team_carry.sh)
endif()

# Seed 001's SSM in a closed loop: the perceived co-worker slows and stops the robot, no d < S while it moves (32 s).
if(NOT CELLMATE_SANITIZE)
  cellmate_scenario_test(ssm_cycle ssm_cycle.sh)
endif()

# Seed 004's Rzeppa assembly in the simulated rig: five balls, the TCP under 0.25 m/s (~40 s); the jam and the run
# without the admittance are campaign runs (~40 s each).
if(NOT CELLMATE_SANITIZE)
  cellmate_scenario_test(rzeppa rzeppa.sh)
  cellmate_scenario_test(rzeppa_jam rzeppa_jam.sh CAMPAIGN)
  cellmate_scenario_test(rzeppa_no_admittance rzeppa_no_admittance.sh CAMPAIGN)
  cellmate_scenario_test(rzeppa_teach rzeppa_teach.sh CAMPAIGN)
endif()

# app: cells built from scenario files exactly as `cellmate run` builds them, run in the simulator; under the
# allocation counter (a cell's step() must make no heap allocation over a real run).
file(GLOB CELLMATE_APP_TESTS CONFIGURE_DEPENDS app/*.cpp)
if(CELLMATE_APP_TESTS AND TARGET cellmate_app)
  cellmate_test(test_app SOURCES ${CELLMATE_APP_TESTS} support/alloc_counter.cpp DEPS cellmate::app LABEL sim)
  target_compile_definitions(test_app PRIVATE CELLMATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Seed 003's cell, scenario 1 once per method (Release only, like box_filling): the cube placed, metrics present.
if(NOT CELLMATE_SANITIZE)
  cellmate_scenario_test(occlusion_pick_short occlusion_pick_scenario.sh)
  # The operator reaching into the worker's path (stop, replan, place) and the grasp_slip fault while carrying.
  foreach(mode operator slip)
    cellmate_scenario_test(occlusion_pick_${mode} occlusion_pick_scenario.sh ${mode})
  endforeach()
endif()

# The include rules of docs/layers.md (which layer may include which, where each third-party header may appear),
# checked over every .hpp/.cpp of cellmate/, apps/, bench/ and tests/.
find_program(CELLMATE_PYTHON3 python3 REQUIRED)
add_test(NAME layers.includes
         COMMAND ${CELLMATE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_includes.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layers.includes PROPERTIES LABELS unit TIMEOUT 60)
