geomhair_add_test_area(image)
geomhair_add_benchmark(bench_skeleton SOURCES bench_skeleton.cpp)
geomhair_add_benchmark(bench_gabor SOURCES bench_gabor.cpp)
geomhair_add_benchmark(bench_orient2d SOURCES bench_orient2d.cpp)
if(TARGET bench_skeleton AND TARGET geomhair_cli)
  # The benchmark also times the whole `geomhair skeleton` command (read, skeleton, graph, paths, JSON).
  add_dependencies(bench_skeleton geomhair_cli)
  target_compile_definitions(bench_skeleton PRIVATE GEOMHAIR_CLI="$<TARGET_FILE:geomhair_cli>")
endif()
