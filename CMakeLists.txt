cmake_minimum_required(VERSION 3.22)
project(hqp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(HQP_BUILD_TESTS "Build the tests" ON)
option(HQP_BUILD_APPS "Build the hqp command-line tool" ON)
option(HQP_BUILD_PYTHON "Build the Python module (nanobind)" ON)
option(HQP_FUZZ "Build the libFuzzer targets of fuzz/ (clang; make fuzz)" OFF)
option(HQP_ALLOCATION_TESTS "Count heap allocations (interposes malloc in tests and the tool: not with sanitizers)" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(proxsuite REQUIRED)
find_package(eiquadprog REQUIRED)
include(cmake/qpOASES.cmake)
include(cmake/mujoco.cmake)
find_package(pinocchio REQUIRED)
find_package(example-robot-data REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)
# Real-time: no OpenMP threads inside Eigen products (Pinocchio's target enables OpenMP).
add_compile_definitions(EIGEN_DONT_PARALLELIZE)

# hqp_add_library(NAME sources...): the library hqp_NAME, exported and
# aliased as hqp::NAME.
function(hqp_add_library name)
  add_library(hqp_${name} ${ARGN})
  set_target_properties(hqp_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME hqp_${name})
  add_library(hqp::${name} ALIAS hqp_${name})
endfunction()

# ---------------------------------------------------------------- core (Eigen only)
hqp_add_library(core
  src/problem/hierarchy.cpp src/problem/conflicts.cpp
  src/solvers/cascade-solver.cpp
  src/solvers/native/native-solver.cpp src/solvers/native/equality.cpp src/solvers/native/optimality.cpp
  src/solvers/native/damped.cpp
  src/solvers/native/damped-identity.cpp
  src/solvers/orthogonal-basis.cpp
  src/solvers/status.cpp)
target_include_directories(hqp_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hqp_core PUBLIC Eigen3::Eigen)

# ---------------------------------------------------------------- transitions (Eigen only)
hqp_add_library(transitions
  src/transitions/activation.cpp
  src/transitions/transition-stack.cpp src/transitions/stack-requests.cpp src/transitions/stack-problems.cpp
  src/transitions/stack-chain.cpp)
target_link_libraries(hqp_transitions PUBLIC hqp_core)

# ---------------------------------------------------------------- QP backends
hqp_add_library(backends
  src/solvers/backends.cpp
  src/solvers/make-solver.cpp
  src/solvers/proxqp-backend.cpp
  src/solvers/eiquadprog-backend.cpp
  src/solvers/qpoases-backend.cpp)
target_link_libraries(hqp_backends PUBLIC hqp_core
  PRIVATE proxsuite::proxsuite eiquadprog::eiquadprog hqp_qpoases)

# ---------------------------------------------------------------- problem files (JSON)
hqp_add_library(io src/io/problem-file.cpp)
target_link_libraries(hqp_io PUBLIC hqp_core PRIVATE nlohmann_json::nlohmann_json)

# ---------------------------------------------------------------- robot model, tasks, formulations, plant
# Only src/robot/robot-model.cpp (algorithms) and src/robot/collision.cpp
# (geometry, coal) include Pinocchio: they are slow to compile. A controller
# links hqp::formulations (tasks, robot, transitions, the native solver with
# them); the cascade's QP backends are hqp::backends, the plant hqp::sim.
get_filename_component(HQP_ERD_PREFIX "${example-robot-data_DIR}/../../.." ABSOLUTE)
hqp_add_library(robot
  src/robot/robot-model.cpp
  src/robot/robot-data-dir.cpp
  src/robot/collision.cpp)
target_link_libraries(hqp_robot PUBLIC hqp_core hqp_transitions PRIVATE pinocchio::pinocchio)
if(HQP_FUZZ)  # the Pinocchio TUs are robot model code, not what the fuzzers explore: build them plain and fast
  set_source_files_properties(src/robot/robot-model.cpp src/robot/collision.cpp PROPERTIES
    COMPILE_OPTIONS "-g0;-fno-sanitize=fuzzer-no-link;-fno-sanitize=address,undefined")
endif()
# The install path only where it is used: a define that differs between
# checkouts on a Pinocchio unit would make ccache compile it again in every clone.
set_source_files_properties(src/robot/robot-data-dir.cpp PROPERTIES COMPILE_DEFINITIONS
  HQP_EXAMPLE_ROBOT_DATA_DIR="${HQP_ERD_PREFIX}/share/example-robot-data/robots")

hqp_add_library(tasks
  src/tasks/task.cpp
  src/tasks/frame-task.cpp
  src/tasks/center-of-mass-task.cpp
  src/tasks/momentum-task.cpp
  src/tasks/joint-task.cpp
  src/tasks/joint-limit-task.cpp
  src/tasks/singularity-split.cpp
  src/tasks/obstacle-task.cpp)
target_link_libraries(hqp_tasks PUBLIC hqp_robot hqp_transitions)

hqp_add_library(formulations
  src/formulations/contacts.cpp
  src/formulations/contact-changes.cpp
  src/formulations/formulation.cpp
  src/formulations/inverse-kinematics.cpp
  src/formulations/inverse-dynamics.cpp
  src/formulations/joint-bounds.cpp)
target_link_libraries(hqp_formulations PUBLIC hqp_tasks hqp_transitions hqp_core PRIVATE hqp_io)

hqp_add_library(sim src/sim/plant.cpp)
target_link_libraries(hqp_sim PUBLIC hqp_robot)
# MuJoCo as the plant (not installed: libmujoco comes from the Python environment).
hqp_add_library(mujoco src/sim/mujoco-plant.cpp)
target_link_libraries(hqp_mujoco PUBLIC hqp_sim PRIVATE hqp_mujoco_lib)

# ---------------------------------------------------------------- scenarios (YAML) and the allocation counter
find_package(yaml-cpp REQUIRED)
hqp_add_library(scenario src/sim/scenario.cpp src/sim/scenario-load.cpp src/sim/scenario-requests.cpp)
target_link_libraries(hqp_scenario PUBLIC hqp_formulations hqp_sim PRIVATE hqp_mujoco hqp_backends yaml-cpp nlohmann_json::nlohmann_json)
# Interposes malloc for the whole process: executables that measure only.
add_library(hqp_alloc_counter STATIC src/diagnostics/alloc-counter.cpp)
target_include_directories(hqp_alloc_counter PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)

# ---------------------------------------------------------------- benchmark cases (hqp bench, make bench)
add_library(hqp_bench_cases STATIC bench/bench-cases.cpp bench/legged-cases.cpp)
target_link_libraries(hqp_bench_cases PUBLIC hqp_formulations hqp_sim hqp_backends PRIVATE nlohmann_json::nlohmann_json)
# TSID (optional, `make bench-deps`): its versions of the Panda and humanoid ticks, side by side.
find_package(tsid CONFIG QUIET)
if(tsid_FOUND)
  message(STATUS "hqp: TSID ${tsid_VERSION} found: the benchmark compares it")
  target_sources(hqp_bench_cases PRIVATE bench/tsid-panda.cpp bench/tsid-humanoid.cpp)
  target_compile_definitions(hqp_bench_cases PRIVATE HQP_HAVE_TSID)
  target_link_libraries(hqp_bench_cases PRIVATE tsid::tsid)
else()
  message(STATUS "hqp: TSID not found: the benchmark runs without it (make bench-deps installs it)")
endif()
# DAQP (optional, `make bench-deps` fetches its C sources): its hierarchical
# mode on the random cases, side by side.
set(HQP_DAQP_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.venv/daqp-0.11.0/csrc" CACHE PATH "DAQP's C sources (make bench-deps)")
if(EXISTS "${HQP_DAQP_DIR}/src/daqp.c")
  message(STATUS "hqp: DAQP found in ${HQP_DAQP_DIR}: the benchmark compares its hierarchical mode")
  enable_language(C)
  file(GLOB daqp_sources "${HQP_DAQP_DIR}/src/*.c")
  add_library(hqp_bench_daqp STATIC ${daqp_sources})
  target_include_directories(hqp_bench_daqp PUBLIC "${HQP_DAQP_DIR}/include")
  set_target_properties(hqp_bench_daqp PROPERTIES C_STANDARD 99 POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(hqp_bench_daqp PUBLIC m)
  target_sources(hqp_bench_cases PRIVATE bench/daqp-hierarchy.cpp)
  target_compile_definitions(hqp_bench_cases PRIVATE HQP_HAVE_DAQP)
  target_link_libraries(hqp_bench_cases PRIVATE hqp_bench_daqp)
else()
  message(STATUS "hqp: DAQP not found: the benchmark runs without it (make bench-deps fetches it)")
endif()
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(hqp-bench bench/hqp-bench.cpp)
  target_link_libraries(hqp-bench PRIVATE hqp_bench_cases benchmark::benchmark)
endif()

# ---------------------------------------------------------------- command-line tool
if(HQP_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  add_executable(hqp apps/hqp.cpp)
  target_link_libraries(hqp PRIVATE hqp_io hqp_backends hqp_formulations hqp_sim hqp_scenario hqp_bench_cases CLI11::CLI11
                                    nlohmann_json::nlohmann_json)
  target_include_directories(hqp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  target_compile_definitions(hqp PRIVATE HQP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                         HQP_PYTHON="${Python_EXECUTABLE}")
  if(HQP_ALLOCATION_TESTS)
    target_link_libraries(hqp PRIVATE hqp_alloc_counter)
    target_compile_definitions(hqp PRIVATE HQP_COUNT_ALLOCATIONS)
  endif()
endif()

# ---------------------------------------------------------------- install / export
set(HQP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hqp)
install(TARGETS hqp_core hqp_transitions hqp_backends hqp_io hqp_robot hqp_tasks hqp_formulations hqp_sim
  EXPORT hqpTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(HQP_BUILD_APPS)
  install(TARGETS hqp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY include/hqp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hqpTargets NAMESPACE hqp:: DESTINATION ${HQP_CMAKE_DIR})
configure_package_config_file(cmake/hqpConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hqpConfig.cmake INSTALL_DESTINATION ${HQP_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hqpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hqpConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/hqpConfigVersion.cmake cmake/qpOASES.cmake
  DESTINATION ${HQP_CMAKE_DIR})

if(HQP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)

# ---------------------------------------------------------------- Python module
# build/python/hqp is the package: __init__.py and the compiled _hqp module.
# `make` points the project's .venv at it with a .pth file.
if(HQP_BUILD_PYTHON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
  find_package(nanobind CONFIG REQUIRED)
  nanobind_add_module(_hqp NB_STATIC python/src/hqp-module.cpp python/src/problem-module.cpp
  python/src/transitions-module.cpp python/src/avoidance-module.cpp)
  target_link_libraries(_hqp PRIVATE hqp_formulations hqp_sim hqp_mujoco hqp_io hqp_backends hqp_transitions hqp_scenario)
  set_target_properties(_hqp PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/hqp)
  foreach(py __init__.py plot.py report.py bench.py video.py)
    configure_file(python/hqp/${py} ${CMAKE_BINARY_DIR}/python/hqp/${py} COPYONLY)
  endforeach()
  # Type stubs for editors and type checkers, generated from the module's signatures and docstrings.
  nanobind_add_stub(_hqp_stub MODULE hqp._hqp OUTPUT ${CMAKE_BINARY_DIR}/python/hqp/_hqp.pyi
                    PYTHON_PATH ${CMAKE_BINARY_DIR}/python DEPENDS _hqp MARKER_FILE ${CMAKE_BINARY_DIR}/python/hqp/py.typed)
endif()

# ---------------------------------------------------------------- examples
add_executable(example-id-controller examples/cpp/id-controller.cpp)
target_link_libraries(example-id-controller PRIVATE hqp_formulations hqp_sim hqp_backends)
