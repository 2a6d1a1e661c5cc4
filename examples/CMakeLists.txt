add_subdirectory(geomhair)
