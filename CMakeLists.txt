cmake_minimum_required(VERSION 3.25)
project(cellmate VERSION 0.1.0 DESCRIPTION "Human-robot collaborative manufacturing cells" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CELLMATE_BUILD_TESTS "Build the tests" ON)
option(CELLMATE_BUILD_BENCH "Build the benchmarks (and link them into `cellmate bench`)" ON)
option(CELLMATE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CELLMATE_WERROR "Treat warnings as errors" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

# --- dependencies (Debian 12 packages; scripts/setup.sh installs them) -----------------------------
# The libraries' own dependencies are found as cmake/cellmateConfig.cmake.in finds them for a consumer.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
include(cellmateDependencies)  # orocos-kdl, urdfdom and OMPL as imported targets; MuJoCo's include fix
include(cellmateUnity)  # CELLMATE_UNITY, cellmate_unity(TARGET): unity builds (asan preset)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(mujoco 2.2 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d aruco objdetect)  # objdetect: HOG people detector
find_package(apriltag REQUIRED)
# planning: OMPL (sampling-based planners; cellmate_deps::ompl from cellmateDependencies) and FCL (collision).
find_package(fcl 0.7 REQUIRED)
# planning: Ceres Solver, the nonlinear least squares of the taught-arc identification (seed 004 eq. (7);
# cellmate/planning/arc_identification.hpp says why). Only cellmate::planning links it.
find_package(Ceres 2 REQUIRED)

# --- warnings / sanitizers ------------------------------------------------------------------------
add_library(cellmate_warnings INTERFACE)
target_compile_options(cellmate_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${CELLMATE_WERROR}>:-Werror>)
if(CELLMATE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- one library per layer ------------------------------------------------------------------------
# Each layer may include only the layers below it (see ARCHITECTURE.md):
#   core  <-  robot  <-  (ik, control, planning, ...)  <-  cells / sim  <-  apps
# cellmate_layer(NAME [SOURCES ...] [DEPS ...]) makes cellmate_NAME (alias cellmate::NAME; header-only without
# SOURCES) and adds it to the global CELLMATE_LAYER_TARGETS, which the install section exports whole: a new
# layer is installed and found by find_package(cellmate) with no edit there.
set_property(GLOBAL PROPERTY CELLMATE_LAYER_TARGETS "")
function(cellmate_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;DEPS" ${ARGN})
  if(L_SOURCES)
    add_library(cellmate_${name} ${L_SOURCES})
    set_target_properties(cellmate_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_include_directories(cellmate_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                       $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    # Warnings are the build's, never a consumer's: BUILD_INTERFACE keeps them out of the export.
    target_link_libraries(cellmate_${name} PUBLIC ${L_DEPS} PRIVATE $<BUILD_INTERFACE:cellmate_warnings>)
    cellmate_unity(cellmate_${name})
  else()
    add_library(cellmate_${name} INTERFACE)
    target_include_directories(cellmate_${name} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(cellmate_${name} INTERFACE ${L_DEPS})
  endif()
  add_library(cellmate::${name} ALIAS cellmate_${name})
  set_target_properties(cellmate_${name} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY CELLMATE_LAYER_TARGETS cellmate_${name})
endfunction()

cellmate_layer(core
  SOURCES cellmate/core/result.cpp cellmate/core/se3.cpp cellmate/core/polynomial.cpp cellmate/core/rng.cpp
          cellmate/core/text.cpp cellmate/core/geometry.cpp cellmate/core/params.cpp
  DEPS Eigen3::Eigen)

cellmate_layer(robot
  SOURCES cellmate/robot/robot_model.cpp cellmate/robot/kinematics.cpp cellmate/robot/dynamics.cpp
          cellmate/robot/kdl.cpp cellmate/robot/urdf.cpp cellmate/robot/builtin.cpp
          cellmate/robot/builtin/panda.cpp cellmate/robot/builtin/gen3_lite.cpp cellmate/robot/builtin/lwr4.cpp
          cellmate/robot/builtin/m20ia_35m_slide.cpp cellmate/robot/builtin/smart_six_base.cpp
          cellmate/robot/builtin/sia5f.cpp
  DEPS cellmate::core cellmate_deps::orocos_kdl cellmate_deps::urdfdom)

# hal: the types a cell and its world (simulator or driver) exchange; header-only.
cellmate_layer(hal DEPS cellmate::core)

# io: scenario files (YAML), later episode logs and reports. sim: the MuJoCo world (only sim includes MuJoCo).
# Their sources are globbed so that new modules need no CMake edit.
file(GLOB CELLMATE_IO_SOURCES CONFIGURE_DEPENDS cellmate/io/*.cpp)
file(GLOB CELLMATE_SIM_SOURCES CONFIGURE_DEPENDS cellmate/sim/*.cpp)
if(CELLMATE_IO_SOURCES)
  cellmate_layer(io SOURCES ${CELLMATE_IO_SOURCES} DEPS cellmate::robot yaml-cpp nlohmann_json::nlohmann_json
                                                   cellmate_deps::zstd cellmate_deps::lz4)
endif()
# Algorithm layers (seed modules), globbed like io/sim. Each depends only on what it names:
#   perception: depth/grey images -> box pose, occupancy grid, items, markers (OpenCV)
#   placing:    where to put an item in a box (seed 000 Alg. 1-2), over a plain grid
#   control:    real-time controllers (impedance, ...) over a RobotModel
#   planning:   trajectories and motion primitives (point-to-point, contact detection)
#   ik:         inverse kinematics (numeric for every robot; analytic all-solution for the Gen3 lite)
#   safety:     separation monitor (speed and separation), force guard, grasp monitor; not a certified safety
#               function (ISO 13849), a design, simulation and validation aid
set(CELLMATE_ALGORITHM_LAYERS)
foreach(layer IN ITEMS perception placing control planning ik safety)
  file(GLOB CELLMATE_${layer}_SOURCES CONFIGURE_DEPENDS cellmate/${layer}/*.cpp)
endforeach()
if(CELLMATE_perception_SOURCES)
  cellmate_layer(perception SOURCES ${CELLMATE_perception_SOURCES} DEPS cellmate::core cellmate::hal ${OpenCV_LIBS}
                apriltag::apriltag)
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::perception)
endif()
if(CELLMATE_placing_SOURCES)
  cellmate_layer(placing SOURCES ${CELLMATE_placing_SOURCES} DEPS cellmate::core)
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::placing)
endif()
if(CELLMATE_control_SOURCES)
  cellmate_layer(control SOURCES ${CELLMATE_control_SOURCES} DEPS cellmate::robot)
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::control)
endif()
if(CELLMATE_ik_SOURCES)
  cellmate_layer(ik SOURCES ${CELLMATE_ik_SOURCES} DEPS cellmate::robot)
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::ik)
endif()
if(CELLMATE_planning_SOURCES)
  cellmate_layer(planning SOURCES ${CELLMATE_planning_SOURCES} DEPS cellmate::robot cellmate_deps::ompl fcl)
  target_link_libraries(cellmate_planning PRIVATE Ceres::ceres)  # arc_identification.cpp only; not in its headers
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::planning)
endif()
if(CELLMATE_safety_SOURCES)
  cellmate_layer(safety SOURCES ${CELLMATE_safety_SOURCES} DEPS cellmate::robot cellmate::hal)
  target_link_libraries(cellmate_safety PUBLIC cellmate_deps::fuzzylite)  # the SSM risk factor (fuzzy_risk.cpp)
  list(APPEND CELLMATE_ALGORITHM_LAYERS cellmate::safety)
endif()

# --- report front end: cellmate/io/report_web bundled once per build and compiled into cellmate::io -----
# npm installs the packages pinned in package-lock.json (three, uplot, esbuild) into the build tree — never the
# source tree; esbuild bundles src/report.js with them; cmake/embed.cpp turns the bundle, the template and the
# style sheet into a C++ source. Without npm (CELLMATE_REPORT_FRONTEND=OFF) the accessors return empty text and
# `cellmate report` says the front end is missing.
option(CELLMATE_REPORT_FRONTEND "Bundle the HTML report's front end with npm at build time" ON)
if(CELLMATE_IO_SOURCES)
  set(CELLMATE_WEB ${CMAKE_CURRENT_SOURCE_DIR}/cellmate/io/report_web)
  set(CELLMATE_WEB_BUILD ${CMAKE_CURRENT_BINARY_DIR}/report_web)
  file(GLOB CELLMATE_WEB_SOURCES CONFIGURE_DEPENDS ${CELLMATE_WEB}/src/*.js)
  file(MAKE_DIRECTORY ${CELLMATE_WEB_BUILD})
  add_executable(cellmate_embed cmake/embed.cpp)
  set(CELLMATE_WEB_BUNDLE "")
  set(CELLMATE_WEB_CSS ${CELLMATE_WEB}/report.css)
  if(CELLMATE_REPORT_FRONTEND)
    find_program(CELLMATE_NPM npm REQUIRED)
    add_custom_command(OUTPUT ${CELLMATE_WEB_BUILD}/npm.stamp
      COMMAND ${CMAKE_COMMAND} -E copy ${CELLMATE_WEB}/package.json ${CELLMATE_WEB}/package-lock.json ${CELLMATE_WEB_BUILD}/
      COMMAND ${CELLMATE_NPM} ci --no-audit --no-fund --loglevel=error
      COMMAND ${CMAKE_COMMAND} -E touch ${CELLMATE_WEB_BUILD}/npm.stamp
      WORKING_DIRECTORY ${CELLMATE_WEB_BUILD}
      DEPENDS ${CELLMATE_WEB}/package.json ${CELLMATE_WEB}/package-lock.json
      COMMENT "report front end: npm ci (three, uplot, esbuild)")
    add_custom_command(OUTPUT ${CELLMATE_WEB_BUILD}/bundle.js
      COMMAND ${CMAKE_COMMAND} -E copy_directory ${CELLMATE_WEB}/src ${CELLMATE_WEB_BUILD}/src
      COMMAND ${CELLMATE_WEB_BUILD}/node_modules/.bin/esbuild src/report.js --bundle --minify --format=iife
              --target=es2020 --legal-comments=eof --log-level=warning --outfile=bundle.js
      WORKING_DIRECTORY ${CELLMATE_WEB_BUILD}
      DEPENDS ${CELLMATE_WEB_BUILD}/npm.stamp ${CELLMATE_WEB_SOURCES}
      COMMENT "report front end: bundling report.js with uPlot and three.js")
    set(CELLMATE_WEB_BUNDLE ${CELLMATE_WEB_BUILD}/bundle.js)
    set(CELLMATE_WEB_CSS ${CELLMATE_WEB_BUILD}/node_modules/uplot/dist/uPlot.min.css+${CELLMATE_WEB}/report.css)
  endif()
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp
    COMMAND cellmate_embed ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp cellmate::io::report_assets
            html_template=${CELLMATE_WEB}/template.html style_css=${CELLMATE_WEB_CSS} bundle_js=${CELLMATE_WEB_BUNDLE}
    DEPENDS cellmate_embed ${CELLMATE_WEB}/template.html ${CELLMATE_WEB}/report.css ${CELLMATE_WEB_BUNDLE}
    COMMENT "report front end: embedding")
  target_sources(cellmate_io PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp)
  set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()

file(GLOB CELLMATE_CELLS_SOURCES CONFIGURE_DEPENDS cellmate/cells/*.cpp)
if(CELLMATE_CELLS_SOURCES)
  cellmate_layer(cells SOURCES ${CELLMATE_CELLS_SOURCES} DEPS cellmate::hal cellmate::robot ${CELLMATE_ALGORITHM_LAYERS})
endif()
if(CELLMATE_SIM_SOURCES)
  find_package(Threads REQUIRED)  # the camera render thread (cellmate/sim/render_worker.hpp)
  cellmate_layer(sim SOURCES ${CELLMATE_SIM_SOURCES} DEPS cellmate::io cellmate::hal cellmate::robot mujoco::mujoco
                ${OpenCV_LIBS} apriltag::apriltag Threads::Threads)
endif()

# app: from a scenario to its cell (io + sim + cells); the CLI and the scenario tests build cells here.
file(GLOB CELLMATE_APP_SOURCES CONFIGURE_DEPENDS cellmate/app/*.cpp)
if(CELLMATE_APP_SOURCES AND CELLMATE_SIM_SOURCES)
  cellmate_layer(app SOURCES ${CELLMATE_APP_SOURCES} DEPS cellmate::io cellmate::sim cellmate::cells)
endif()

# libompl exports instances of Eigen templates (JacobiSVD<MatrixXd>) built differently from liborocos-kdl's, and the
# library loaded first serves both: with OMPL first, KDL's LMA solver (the benchmarks' peer) fails Eigen's
# "computeU()" assertion. CMake's link order of the two varies with the layers' dependencies, so an executable that
# runs KDL's solvers names KDL on the link line before everything else (DT_NEEDED order = load order).
function(cellmate_kdl_loads_first target)
  target_link_options(${target} PRIVATE "LINKER:--push-state,--no-as-needed" "${CELLMATE_OROCOS_KDL_LIBRARY}"
                      "LINKER:--pop-state")
endfunction()

# --- benchmarks (an object library: linked into `cellmate bench` and into cellmate_benchmarks) -----
if(CELLMATE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB CELLMATE_BENCH_SOURCES CONFIGURE_DEPENDS bench/bench_*.cpp)
  list(REMOVE_ITEM CELLMATE_BENCH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_main.cpp)
  add_library(cellmate_bench_suite OBJECT ${CELLMATE_BENCH_SOURCES})
  target_link_libraries(cellmate_bench_suite PUBLIC cellmate::robot cellmate::sim cellmate::cells
                                             ${CELLMATE_ALGORITHM_LAYERS} benchmark::benchmark
                                             PRIVATE cellmate_warnings)
  add_executable(cellmate_benchmarks bench/bench_main.cpp)
  cellmate_kdl_loads_first(cellmate_benchmarks)
  target_link_libraries(cellmate_benchmarks PRIVATE cellmate_bench_suite cellmate_warnings)
endif()

# --- the command-line tool ------------------------------------------------------------------------
file(GLOB CELLMATE_CLI_SOURCES CONFIGURE_DEPENDS apps/cellmate/*.cpp)
add_executable(cellmate ${CELLMATE_CLI_SOURCES})
cellmate_kdl_loads_first(cellmate)
target_link_libraries(cellmate PRIVATE cellmate::robot cellmate::io cellmate::sim cellmate::cells cellmate::app CLI11::CLI11 nlohmann_json::nlohmann_json cellmate_warnings)
target_compile_definitions(cellmate PRIVATE CELLMATE_VERSION="${PROJECT_VERSION}"
                                            CELLMATE_HAVE_BENCH=$<BOOL:${CELLMATE_BUILD_BENCH}>)
# Each CLI source compiles CLI11 (its validators are objects in the header), nlohmann_json and Eigen again; as one
# translation unit the CLI takes 22 s of compile CPU instead of 113 s (Release, measured for issue 18).
option(CELLMATE_UNITY_CLI "Compile the cellmate CLI's sources as one translation unit (unity build)" ON)
if(CELLMATE_UNITY_CLI)
  set_target_properties(cellmate PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()
if(CELLMATE_BUILD_BENCH)
  target_link_libraries(cellmate PRIVATE cellmate_bench_suite)
endif()

# --- tests ----------------------------------------------------------------------------------------
if(CELLMATE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# --- install: find_package(cellmate) gives cellmate::core, cellmate::robot, ... ------------------
# Every layer made by cellmate_layer() above, so that each installed header has its library; their
# dependencies are found again by cmake/cellmateConfig.cmake.in.
get_property(CELLMATE_LAYER_TARGETS GLOBAL PROPERTY CELLMATE_LAYER_TARGETS)
install(TARGETS ${CELLMATE_LAYER_TARGETS} EXPORT cellmateTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS cellmate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY cellmate/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cellmate FILES_MATCHING PATTERN "*.hpp")
install(EXPORT cellmateTargets NAMESPACE cellmate:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cellmate)
configure_package_config_file(cmake/cellmateConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/cellmateConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cellmate)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cellmateConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cellmateConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/cellmateConfigVersion.cmake
              cmake/cellmateDependencies.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cellmate)
