# The reference driver: one executable `geomhair` with subcommands, each in commands/<name>.cpp.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(geomhair_cli main.cpp ${command_sources})
target_link_libraries(geomhair_cli PRIVATE geomhair::geomhair geomhair_build_flags)
target_include_directories(geomhair_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(geomhair_cli PROPERTIES OUTPUT_NAME geomhair CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON
                      CXX_EXTENSIONS OFF RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(geomhair_cli PRIVATE GEOMHAIR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# One translation unit per 8 command files: the commands share most of the library's inline code,
# which a unity batch parses and compiles once (command files keep file-local names unique).
set_target_properties(geomhair_cli PROPERTIES UNITY_BUILD ${GEOMHAIR_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 8)
target_precompile_headers(geomhair_cli PRIVATE <Eigen/Core> <Eigen/Dense> <vector> <string> <algorithm> <cmath>)
# The shipped weights (models/*.safetensors) are built into the executable.
include(geomhair_embed_models)
geomhair_embed_models(geomhair_cli)
if(GEOMHAIR_INSTALL)
  install(TARGETS geomhair_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  file(GLOB shipped_models CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/models/*.safetensors)
  install(FILES ${shipped_models} DESTINATION ${CMAKE_INSTALL_DATADIR}/geomhair/models)
endif()
