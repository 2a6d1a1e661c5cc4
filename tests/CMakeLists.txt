# Tests: one executable per area (tests/<area>/*.cpp), one CTest test per doctest TEST_CASE.
#
# An area's tests/<area>/CMakeLists.txt calls geomhair_add_test_area(<area> [LIBS ...]) and
# geomhair_add_benchmark(<name> SOURCES ... [LIBS ...]) for its benchmarks (bench_*.cpp).
# A test that cannot run here (no ../shared data, no Python peer) prints GEOMHAIR_SKIPPED and is
# reported by CTest as skipped, not passed (see tests/support/geomhair_test.hpp).

find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)
find_package(Python3 COMPONENTS Interpreter)

set(GEOMHAIR_PEER_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with numpy, scikit-image and torch for peer tests")
get_filename_component(GEOMHAIR_SHARED_DIR_DEFAULT "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
set(GEOMHAIR_SHARED_DIR "${GEOMHAIR_SHARED_DIR_DEFAULT}" CACHE PATH "The ../shared folder with test data")

add_library(geomhair_test_main STATIC support/test_main.cpp)
target_link_libraries(geomhair_test_main PUBLIC geomhair::geomhair doctest::doctest geomhair_build_flags)
target_include_directories(geomhair_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_features(geomhair_test_main PUBLIC cxx_std_20)
target_compile_definitions(geomhair_test_main PUBLIC
  GEOMHAIR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GEOMHAIR_SHARED_DIR="${GEOMHAIR_SHARED_DIR}"
  GEOMHAIR_PYTHON="${GEOMHAIR_PEER_PYTHON}"
  GEOMHAIR_BINARY_DIR="${PROJECT_BINARY_DIR}"
  $<$<BOOL:${GEOMHAIR_SANITIZE}>:GEOMHAIR_SANITIZED=1>)


set(GEOMHAIR_UNITY_BATCH 16 CACHE STRING "Test files per unity batch")

# geomhair_add_test_area(<area> [LIBS libs...] [SOURCES extra...])
function(geomhair_add_test_area area)
  cmake_parse_arguments(ARG "" "" "LIBS;SOURCES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/bench_[^/]*\\.cpp$")
  set(target geomhair_test_${area})
  add_executable(${target} ${sources} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE geomhair_test_main ${ARG_LIBS})
  set_target_properties(${target} PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  if(GEOMHAIR_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${GEOMHAIR_UNITY_BATCH})
  endif()
  target_precompile_headers(${target} PRIVATE <doctest/doctest.h> <Eigen/Core> <Eigen/Dense> <vector> <string>
                            <algorithm> <cmath>)
  if(TARGET geomhair_cli)
    # Tests of the driver run the executable built from examples/geomhair.
    add_dependencies(${target} geomhair_cli)
    target_compile_definitions(${target} PRIVATE GEOMHAIR_CLI="$<TARGET_FILE:geomhair_cli>")
  endif()
  doctest_discover_tests(${target}
    TEST_PREFIX "${area}/"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    ADD_LABELS 1
    PROPERTIES LABELS "${area}" SKIP_REGULAR_EXPRESSION "GEOMHAIR_SKIPPED" TIMEOUT 600)
endfunction()

# geomhair_add_benchmark(<name> SOURCES files... [LIBS libs...] [QUICK_ARGS args...])
# Builds the benchmark and registers "bench/<name>" running it with --quick (label "bench").
function(geomhair_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;QUICK_ARGS" ${ARGN})
  if(NOT GEOMHAIR_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE geomhair_test_main ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE DOCTEST_CONFIG_DISABLE)
  set_target_properties(${name} PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  if(NOT GEOMHAIR_SANITIZE)
    if(NOT ARG_QUICK_ARGS)
      set(ARG_QUICK_ARGS --quick)
    endif()
    add_test(NAME bench/${name} COMMAND ${name} ${ARG_QUICK_ARGS} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(bench/${name} PROPERTIES LABELS bench SKIP_REGULAR_EXPRESSION "GEOMHAIR_SKIPPED" TIMEOUT 900)
  endif()
endfunction()

file(GLOB area_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${area_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The umbrella header compiles as C++17, and the single header compiles alone. These are compile
# checks (their programs only return 0), so the sanitizer build, which adds nothing to them, skips them.
if(NOT GEOMHAIR_SANITIZE)
  add_executable(geomhair_cxx17_check compile_checks/cxx17_check.cpp)
  target_link_libraries(geomhair_cxx17_check PRIVATE geomhair::geomhair geomhair_build_flags)
  set_target_properties(geomhair_cxx17_check PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  add_test(NAME compile/cxx17_umbrella COMMAND geomhair_cxx17_check)

  add_executable(geomhair_single_include_check compile_checks/single_include_check.cpp)
  target_include_directories(geomhair_single_include_check PRIVATE ${PROJECT_SOURCE_DIR}/single_include
                             ${GEOMHAIR_STB_INCLUDE_DIR})
  # Deliberately without OpenMP: the serial fallback of every parallel loop must compile warning-free too.
  target_link_libraries(geomhair_single_include_check PRIVATE Eigen3::Eigen nanoflann::nanoflann geomhair_build_flags)
  set_target_properties(geomhair_single_include_check PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
  add_test(NAME compile/single_include COMMAND geomhair_single_include_check)
endif()

option(GEOMHAIR_CHECK_SINGLE_INCLUDE "Test that single_include/ matches include/" ON)
if(Python3_Interpreter_FOUND AND GEOMHAIR_CHECK_SINGLE_INCLUDE)
  add_test(NAME compile/single_include_fresh
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/.ci/amalgamate.py --check
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# The areas depend downwards only, as docs/architecture.md's table says.
if(Python3_Interpreter_FOUND)
  add_test(NAME compile/layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/.ci/check_layers.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# find_package(geomhair) from an installed copy, in a project outside this tree.
if(NOT GEOMHAIR_SANITIZE)
  add_test(NAME package/find_package_consumer
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-test
                   -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(package/find_package_consumer PROPERTIES TIMEOUT 600)
endif()
