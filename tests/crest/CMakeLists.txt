geomhair_add_test_area(crest)

# The CGAL Ridges_3 peer benchmark (CGAL is GPL: only this benchmark links it).
find_package(CGAL QUIET)
if(CGAL_FOUND)
  include(CGAL_Eigen3_support)
  if(TARGET CGAL::Eigen3_support)
    geomhair_add_benchmark(bench_crest SOURCES bench_crest.cpp LIBS CGAL::CGAL CGAL::Eigen3_support)
  endif()
endif()
