geomhair_add_test_area(batch)
# A one-node Slurm cluster on localhost running docs/slurm_batch.sh as a job array (skipped where
# the daemons cannot start: not root, or slurm-wlm and munge not installed).
if(TARGET geomhair_cli AND NOT GEOMHAIR_SANITIZE)
  add_test(NAME batch/slurm_array
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/slurm_array.sh $<TARGET_FILE:geomhair_cli> ${PROJECT_BINARY_DIR}/test-tmp/slurm_array)
  set_tests_properties(batch/slurm_array PROPERTIES LABELS "batch;cluster" SKIP_REGULAR_EXPRESSION "GEOMHAIR_SKIPPED"
                       TIMEOUT 400)
endif()
