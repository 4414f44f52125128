# Unity builds (CMake UNITY_BUILD) of the libraries and the test binaries: each target's sources compiled as one
# translation unit, so the headers every file includes (Eigen, GoogleTest, OpenCV, MuJoCo, the cellmate headers)
# are parsed, their templates instantiated and their inline functions compiled once per target instead of once per
# file. The asan preset turns it on (CELLMATE_UNITY); Release compiles every file alone, so that a .cpp or a header
# missing an include, and the meaning of each file on its own, stay checked there.
#
# One translation unit shares one anonymous namespace: two files of a target that define the same helper name there
# (kPi, bad(), a test's Rig or vec()) do not compile together. Such a file is listed below and compiled alone
# (SKIP_UNITY_BUILD_INCLUSION); a target whose files nearly all collide is built without unity. A new colliding file
# shows up as a redefinition or ambiguity error in the ASan build only: list it here (or rename its helper). The
# Release build stays the reference for a file's behaviour on its own: a helper with the same name but another
# signature would become an overload in the unity TU (measured in docs/testing.md, Decisions).
option(CELLMATE_UNITY "Compile each library and test binary as one translation unit (unity build; asan preset)" OFF)

# Paths relative to the project's root.
set(CELLMATE_UNITY_SKIP
  # libraries: anonymous-namespace helpers of the same name as an earlier file of the layer's
  cellmate/perception/box_measurement.cpp cellmate/perception/people_cloud.cpp cellmate/perception/people_fusion.cpp
  cellmate/perception/people_pipeline.cpp
  cellmate/ik/gen3_lite_ik.cpp
  cellmate/planning/joint_planner.cpp
  cellmate/safety/separation_monitor.cpp cellmate/safety/ssm.cpp cellmate/safety/supervisor.cpp
  cellmate/safety/team_index.cpp
  cellmate/cells/occlusion_pick.cpp cellmate/cells/people_safety.cpp cellmate/cells/team_carry.cpp
  cellmate/io/mcap_writer.cpp cellmate/io/report.cpp cellmate/io/scenario_schema.cpp
  cellmate/sim/human.cpp cellmate/sim/raster.cpp cellmate/sim/ros_conventions.cpp cellmate/sim/simulation.cpp
  # tests
  tests/robot/test_builtin_data.cpp tests/robot/test_urdf.cpp
  tests/placing/test_reorganize.cpp
  tests/planning/test_joint_planner.cpp tests/planning/test_joint_trajectory.cpp tests/planning/test_occlusion.cpp
  tests/planning/test_rzeppa_trajectory.cpp
  tests/ik/test_ik_status.cpp
  tests/perception/test_box_measurement.cpp tests/perception/test_conveyor.cpp tests/perception/test_hand_detection.cpp
  tests/perception/test_items_detection.cpp tests/perception/test_layer.cpp tests/perception/test_occupancy_grid.cpp
  tests/sim/test_box_measurement_sim.cpp tests/sim/test_camera.cpp tests/sim/test_episode_recorder.cpp
  tests/sim/test_human.cpp tests/sim/test_people_sim.cpp tests/sim/test_perception_sim.cpp tests/sim/test_raster.cpp
  tests/sim/test_scenario_marker.cpp tests/sim/test_pfl_contacts.cpp)
# Test binaries whose files define the same names almost everywhere (kNaN, Rig, kScenarios): no unity build.
set(CELLMATE_UNITY_OFF test_cells test_app test_safety)

# cellmate_unity(TARGET): TARGET as one translation unit when CELLMATE_UNITY is on, the files above compiled alone.
# Called from the directory that adds TARGET (source file properties are per directory).
function(cellmate_unity target)
  if(NOT CELLMATE_UNITY OR target IN_LIST CELLMATE_UNITY_OFF)
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  get_target_property(sources ${target} SOURCES)
  foreach(src IN LISTS sources)
    cmake_path(ABSOLUTE_PATH src BASE_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} NORMALIZE OUTPUT_VARIABLE abs)
    cmake_path(RELATIVE_PATH abs BASE_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE rel)
    if(rel IN_LIST CELLMATE_UNITY_SKIP)
      set_source_files_properties(${src} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
    endif()
  endforeach()
endfunction()
