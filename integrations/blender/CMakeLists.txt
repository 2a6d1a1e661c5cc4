# The Blender add-on's test: `blender -b` on the demo's strands (tests/run_blender_test.py);
# skipped where Blender is not installed.
add_test(NAME blender/addon
         COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_blender_test.py --cli $<TARGET_FILE:geomhair_cli>
                 --module-dir ${PROJECT_BINARY_DIR}/python --out ${PROJECT_BINARY_DIR}/blender_test --blender blender)
set_tests_properties(blender/addon PROPERTIES LABELS blender SKIP_REGULAR_EXPRESSION "GEOMHAIR_SKIPPED" TIMEOUT 600)
