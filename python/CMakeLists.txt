# The Python module `geomhair`: the package python/geomhair/ with its compiled core
# (geomhair_module.cpp, one translation unit) assembled in <build>/python/geomhair/, so that
# PYTHONPATH=<build>/python makes `import geomhair` work; `cmake --install` puts it into the
# prefix's Python path (below).

set(package_dir ${PROJECT_BINARY_DIR}/python/geomhair)

pybind11_add_module(geomhair_python MODULE NO_EXTRAS geomhair_module.cpp)
target_link_libraries(geomhair_python PRIVATE geomhair::geomhair geomhair_build_flags)
# The shipped weights (models/*.safetensors) are built in, as in the driver (codec and prior choices).
include(geomhair_embed_models)
geomhair_embed_models(geomhair_python)
# The CLI's reconstruct options (examples/geomhair/commands/recon_run_options.hpp).
target_include_directories(geomhair_python PRIVATE ${PROJECT_SOURCE_DIR}/examples/geomhair)
set_target_properties(geomhair_python PROPERTIES OUTPUT_NAME _geomhair LIBRARY_OUTPUT_DIRECTORY ${package_dir}
                      CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# The pure-Python files, copied next to the compiled core whenever they change.
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/geomhair/*.py)
set(package_copies "")
foreach(src IN LISTS package_sources)
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${package_dir}/${name} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${package_dir}/${name}
                     DEPENDS ${src} COMMENT "python/geomhair/${name}")
  list(APPEND package_copies ${package_dir}/${name})
endforeach()
add_custom_target(geomhair_python_files DEPENDS ${package_copies})
add_dependencies(geomhair_python geomhair_python_files)

if(GEOMHAIR_INSTALL)
  # Into <prefix>/lib/pythonX.Y/dist-packages for /usr/local (Debian's path for local installs),
  # <prefix>/lib/pythonX.Y/site-packages elsewhere (e.g. --prefix ~/.local: the user's site);
  # decided at install time, so `cmake --install build --prefix P` follows P. Set
  # GEOMHAIR_PYTHON_INSTALL_DIR (absolute or relative to the prefix) to choose.
  set(GEOMHAIR_PYTHON_INSTALL_DIR "" CACHE STRING "Where cmake --install puts the geomhair package (empty: automatic)")
  set(pyver "python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}")
  install(CODE "
    set(dir \"${GEOMHAIR_PYTHON_INSTALL_DIR}\")
    if(NOT dir)
      if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr/local\")
        set(dir lib/${pyver}/dist-packages)
      else()
        set(dir lib/${pyver}/site-packages)
      endif()
    endif()
    if(NOT IS_ABSOLUTE \"\${dir}\")
      set(dir \"\${CMAKE_INSTALL_PREFIX}/\${dir}\")
    endif()
    file(INSTALL DESTINATION \"\${dir}/geomhair\" TYPE FILE FILES ${package_sources})
    file(INSTALL DESTINATION \"\${dir}/geomhair\" TYPE MODULE FILES \"$<TARGET_FILE:geomhair_python>\")
  " COMPONENT python)
endif()

if(GEOMHAIR_BUILD_TESTS)
  # The pytest suite (python/tests, seconds), one CTest test; skipped where pytest is missing.
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest" RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    add_test(NAME python/pytest COMMAND ${CMAKE_COMMAND} -E echo "GEOMHAIR_SKIPPED: ${Python_EXECUTABLE} has no pytest (python3-pytest)")
  else()
    add_test(NAME python/pytest COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  endif()
  set(test_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "GEOMHAIR_SHARED_DIR=${GEOMHAIR_SHARED_DIR}" "PYTHONDONTWRITEBYTECODE=1")
  if(TARGET geomhair_cli)
    list(APPEND test_env "GEOMHAIR_CLI=$<TARGET_FILE:geomhair_cli>")
  endif()
  if(GEOMHAIR_INSTALL)
    add_test(NAME python/install COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
             -DWORK_DIR=${PROJECT_BINARY_DIR}/python-install-test -DPYTHON=${Python_EXECUTABLE}
             -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.cmake)
    set_tests_properties(python/install PROPERTIES LABELS python TIMEOUT 120)
  endif()
  set_tests_properties(python/pytest PROPERTIES LABELS python ENVIRONMENT "${test_env}" SKIP_REGULAR_EXPRESSION "GEOMHAIR_SKIPPED"
                       TIMEOUT 300)
endif()
