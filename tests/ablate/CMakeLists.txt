rb_test(ablate_test
  SOURCES grid_test.cc driver_test.cc merge_test.cc parallel_run_test.cc plan_test.cc
          workers_test.cc
  DEPS rb::ablate rb::store rb::common rb::vlm_loopback)

# the CLI end to end: two shards of the small grid, merged (replanbench merge)
if(TARGET replanbench)
  set(_rb_merge_dir ${PROJECT_BINARY_DIR}/tests/ablate/cli_merge)
  add_test(NAME ablate_cli_merge
    COMMAND sh -c "rm -rf '${_rb_merge_dir}' && \
      $<TARGET_FILE:replanbench> ablate --grid '${PROJECT_SOURCE_DIR}/tests/data/ablate/small_grid.json' \
        --out '${_rb_merge_dir}/s0' --shard 0/2 --jobs 2 --quiet > /dev/null && \
      $<TARGET_FILE:replanbench> ablate --grid '${PROJECT_SOURCE_DIR}/tests/data/ablate/small_grid.json' \
        --out '${_rb_merge_dir}/s1' --shard 1/2 --jobs 2 --quiet > /dev/null && \
      $<TARGET_FILE:replanbench> merge --out '${_rb_merge_dir}/merged' '${_rb_merge_dir}/s0' '${_rb_merge_dir}/s1' && \
      rm -rf '${_rb_merge_dir}'")
  set_tests_properties(ablate_cli_merge PROPERTIES PASS_REGULAR_EXPRESSION "merge: 2 shard run\\(s\\) -> .*: 32 episode\\(s\\)")
endif()
