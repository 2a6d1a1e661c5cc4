# The crest tests run the same algorithms on OpenMesh and CGAL Surface_mesh copies of their
# meshes (through the mesh area's adapter headers) when both are installed. CGAL is GPL: only
# tests and the benchmark link it, no library header includes it.
find_package(OpenMesh QUIET)
find_package(CGAL QUIET)
if(TARGET OpenMeshCore AND CGAL_FOUND)
  geomhair_add_test_area(crest LIBS OpenMeshCore CGAL::CGAL)
  target_compile_definitions(geomhair_test_crest PRIVATE GEOMHAIR_TEST_ADAPTERS=1)
else()
  geomhair_add_test_area(crest)
endif()

# The CGAL Ridges_3 peer benchmark.
if(CGAL_FOUND)
  include(CGAL_Eigen3_support)
  if(TARGET CGAL::Eigen3_support)
    geomhair_add_benchmark(bench_crest SOURCES bench_crest.cpp LIBS CGAL::CGAL CGAL::Eigen3_support)
  endif()
endif()
