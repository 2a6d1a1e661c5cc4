# The adapter tests and bench_halfedge compare against OpenMesh and CGAL (Debian libopenmesh-dev,
# libcgal-dev); both are header-only for geomhair and only the adapter headers include them.
find_package(OpenMesh REQUIRED)
find_package(CGAL REQUIRED)
geomhair_add_test_area(mesh LIBS OpenMeshCore CGAL::CGAL)
geomhair_add_benchmark(bench_halfedge SOURCES bench_halfedge.cpp LIBS OpenMeshCore)
geomhair_add_benchmark(bench_aabb SOURCES bench_aabb.cpp LIBS CGAL::CGAL)
