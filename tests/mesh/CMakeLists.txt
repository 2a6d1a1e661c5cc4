# The adapter tests and bench_halfedge compare against OpenMesh and CGAL (Debian libopenmesh-dev,
# libcgal-dev); both are header-only for geomhair and only the adapter headers include them.
find_package(OpenMesh REQUIRED)
find_package(CGAL REQUIRED)
geomhair_add_test_area(mesh LIBS OpenMeshCore CGAL::CGAL)
geomhair_add_benchmark(bench_halfedge SOURCES bench_halfedge.cpp LIBS OpenMeshCore CGAL::CGAL)
geomhair_add_benchmark(bench_aabb SOURCES bench_aabb.cpp LIBS CGAL::CGAL)

# The adapter headers are outside the umbrella, so the C++17 umbrella check does not see them.
add_executable(geomhair_mesh_adapters_cxx17 compile_checks/adapters_cxx17.cpp)
target_link_libraries(geomhair_mesh_adapters_cxx17 PRIVATE geomhair::geomhair geomhair_build_flags OpenMeshCore CGAL::CGAL)
set_target_properties(geomhair_mesh_adapters_cxx17 PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
add_test(NAME mesh/adapters_cxx17 COMMAND geomhair_mesh_adapters_cxx17)
set_tests_properties(mesh/adapters_cxx17 PROPERTIES LABELS mesh)
