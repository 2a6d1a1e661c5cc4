# `cmake --install` of the Python module into a scratch prefix, then `import geomhair` from it
# (CTest python/install): cmake -DBUILD_DIR=... -DWORK_DIR=... -DPYTHON=... -P this
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --component python --prefix ${WORK_DIR}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install --component python failed:\n${out}\n${err}")
endif()
file(GLOB_RECURSE inits ${WORK_DIR}/__init__.py)
list(LENGTH inits n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one installed geomhair/__init__.py, found: ${inits}")
endif()
get_filename_component(pkg ${inits} DIRECTORY)
get_filename_component(site ${pkg} DIRECTORY)
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${site} ${PYTHON} -c
                "import geomhair; p, c = geomhair.synth('straight', 1, strands=3); print(geomhair.__file__, len(c))"
                WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^${site}/geomhair/__init__.py 3")
  message(FATAL_ERROR "import geomhair from ${site} failed (${rc}):\n${out}\n${err}")
endif()
message(STATUS "installed into ${site}: ${out}")
