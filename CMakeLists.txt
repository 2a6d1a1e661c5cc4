cmake_minimum_required(VERSION 3.16)
project(geomhair VERSION 0.1.0 DESCRIPTION "Hair strands from colorless 3D geometry" LANGUAGES CXX)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(GEOMHAIR_TOP_LEVEL ON)
else()
  set(GEOMHAIR_TOP_LEVEL OFF)
endif()

option(GEOMHAIR_BUILD_TESTS "Build the tests" ${GEOMHAIR_TOP_LEVEL})
option(GEOMHAIR_BUILD_EXAMPLES "Build the geomhair driver and examples" ${GEOMHAIR_TOP_LEVEL})
option(GEOMHAIR_BUILD_BENCHMARKS "Build the benchmarks (need OpenMesh, CGAL and python3-torch peers)" ${GEOMHAIR_TOP_LEVEL})
option(GEOMHAIR_USE_OPENMP "Run parallel loops with OpenMP" ON)
option(GEOMHAIR_WERROR "Compile tests and examples with -Wall -Wextra -Werror" ${GEOMHAIR_TOP_LEVEL})
option(GEOMHAIR_SANITIZE "Build tests and examples with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GEOMHAIR_INSTALL "Generate the install target" ON)
set(GEOMHAIR_PYTHON_EXECUTABLE "" CACHE FILEPATH "Python the module is built for (default: /usr/bin/python3 where it exists, else the one found)")
option(GEOMHAIR_UNITY_BUILD "Compile tests and the driver in unity batches (faster full builds; OFF for quick incremental edits)" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_path(GEOMHAIR_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
if(GEOMHAIR_USE_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
endif()

# The library: headers only.
add_library(geomhair INTERFACE)
add_library(geomhair::geomhair ALIAS geomhair)
target_include_directories(geomhair INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(geomhair SYSTEM INTERFACE $<BUILD_INTERFACE:${GEOMHAIR_STB_INCLUDE_DIR}>)
target_compile_features(geomhair INTERFACE cxx_std_17)
target_link_libraries(geomhair INTERFACE Eigen3::Eigen nanoflann::nanoflann)
if(GEOMHAIR_USE_OPENMP AND OpenMP_CXX_FOUND)
  target_link_libraries(geomhair INTERFACE OpenMP::OpenMP_CXX)
endif()

# Warning and sanitizer flags for everything this project compiles itself.
add_library(geomhair_build_flags INTERFACE)
if(GEOMHAIR_WERROR)
  target_compile_options(geomhair_build_flags INTERFACE -Wall -Wextra -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
    # GCC 12's false positives inside libstdc++'s std::string (GCC bugs 105329, 105651, 107138)
    # fire on correct code at -O2/-O3 (the more so in unity builds, which inline more); they are the
    # only warnings switched off.
    target_compile_options(geomhair_build_flags INTERFACE -Wno-restrict -Wno-stringop-overflow -Wno-stringop-overread
                           -Wno-array-bounds)
  endif()
endif()
if(GEOMHAIR_SANITIZE)
  target_compile_options(geomhair_build_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all
                         -fno-omit-frame-pointer)
  target_link_options(geomhair_build_flags INTERFACE -fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

if(GEOMHAIR_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(GEOMHAIR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The Python module `geomhair` (python/, built into build/python/): on when pybind11 (Debian
# python3-pybind11) and the Python headers are found, off in sanitizer builds (a sanitized
# module cannot be loaded by a plain interpreter).
if(NOT DEFINED GEOMHAIR_PYTHON OR GEOMHAIR_PYTHON)
  if(NOT GEOMHAIR_PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(GEOMHAIR_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for" FORCE)
  endif()
  if(GEOMHAIR_PYTHON_EXECUTABLE)
    set(Python_EXECUTABLE ${GEOMHAIR_PYTHON_EXECUTABLE})
  endif()
  find_package(Python 3.7 COMPONENTS Interpreter Development.Module QUIET)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
endif()
if(pybind11_FOUND AND NOT GEOMHAIR_SANITIZE)
  set(geomhair_python_default ON)
else()
  set(geomhair_python_default OFF)
endif()
option(GEOMHAIR_PYTHON "Build the Python module geomhair into build/python (needs python3-pybind11)" ${geomhair_python_default})
if(GEOMHAIR_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "GEOMHAIR_PYTHON needs pybind11 and the Python headers (Debian: python3-pybind11 python3-dev)")
  endif()
  add_subdirectory(python)
  if(GEOMHAIR_BUILD_TESTS AND TARGET geomhair_cli)
    add_subdirectory(integrations/blender)
  endif()
endif()

if(GEOMHAIR_INSTALL)
  install(TARGETS geomhair EXPORT geomhairTargets)
  install(DIRECTORY include/geomhair DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT geomhairTargets NAMESPACE geomhair:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/geomhair)
  configure_package_config_file(cmake/geomhairConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/geomhairConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/geomhair)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/geomhairConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/geomhairConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/geomhairConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/geomhair)
endif()
