geomhair_add_test_area(recon)
geomhair_add_benchmark(bench_reconstruct SOURCES bench_reconstruct.cpp)
if(TARGET bench_reconstruct)
  # The benchmark drives the geomhair executable (`geomhair demo`) instead of compiling the
  # pipeline a third time.
  add_dependencies(bench_reconstruct geomhair_cli)
  target_compile_definitions(bench_reconstruct PRIVATE GEOMHAIR_CLI="$<TARGET_FILE:geomhair_cli>")
endif()
# The learned strand codec against PCA v0 (held-out errors) and a PyTorch copy of its decoder.
geomhair_add_benchmark(bench_codec SOURCES bench_codec.cpp)
geomhair_add_benchmark(bench_real SOURCES bench_real.cpp)
if(TARGET bench_real)
  # Drives the geomhair executable (scan-mesh, reconstruct, convert, eval) on ../shared's real strands.
  add_dependencies(bench_real geomhair_cli)
  target_compile_definitions(bench_real PRIVATE GEOMHAIR_CLI="$<TARGET_FILE:geomhair_cli>")
endif()
# The scaling benchmark (time and peak memory against scan faces and output strands; the full
# sizes are a manual command, see the README): its quick mode, one tiny run.
if(GEOMHAIR_BUILD_BENCHMARKS AND NOT GEOMHAIR_SANITIZE AND TARGET geomhair_cli)
  add_test(NAME bench/bench_scaling COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bench_scaling.sh --quick --cli $<TARGET_FILE:geomhair_cli>)
  set_tests_properties(bench/bench_scaling PROPERTIES LABELS bench TIMEOUT 300)
endif()
