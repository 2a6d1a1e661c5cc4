# TEED in the 2D guides (issue 15): training data, teed-train, the detector, the converter and
# the shipped weights. Its own area so that it builds without the recon area's other tests.
geomhair_add_test_area(teed)
geomhair_add_benchmark(bench_teed SOURCES bench_teed.cpp)
