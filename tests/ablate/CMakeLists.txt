rb_test(ablate_test
  SOURCES grid_test.cc driver_test.cc merge_test.cc parallel_run_test.cc plan_test.cc
  DEPS rb::ablate rb::store rb::common)
