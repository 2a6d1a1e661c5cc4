geomhair_add_test_area(nn)
geomhair_add_benchmark(bench_nn SOURCES bench_nn.cpp)
