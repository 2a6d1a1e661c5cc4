# Installs geomhair into a scratch prefix and builds a tiny outside project against it with
# find_package(geomhair CONFIG REQUIRED). Run by CTest: cmake -DSOURCE_DIR=... -DWORK_DIR=... -P this
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run_step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "step failed (${result}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

set(gen_args)
if(GENERATOR)
  set(gen_args -G ${GENERATOR})
endif()

run_step(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/geomhair-build ${gen_args}
         -DGEOMHAIR_BUILD_TESTS=OFF -DGEOMHAIR_BUILD_EXAMPLES=OFF -DGEOMHAIR_BUILD_BENCHMARKS=OFF -DGEOMHAIR_PYTHON=OFF
         -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix)
run_step(${CMAKE_COMMAND} --install ${WORK_DIR}/geomhair-build)
if(NOT EXISTS ${WORK_DIR}/prefix/share/cmake/geomhair/geomhairConfigVersion.cmake)
  message(FATAL_ERROR "install did not write geomhairConfigVersion.cmake")
endif()
run_step(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer/project -B ${WORK_DIR}/consumer-build ${gen_args}
         -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
run_step(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer-build)
if(EXISTS ${WORK_DIR}/consumer-build/consumer)
  run_step(${WORK_DIR}/consumer-build/consumer)
else()
  message(FATAL_ERROR "the consumer executable was not built")
endif()
message(STATUS "find_package(geomhair) consumer OK")
