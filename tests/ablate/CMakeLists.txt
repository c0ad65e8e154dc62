rb_test(ablate_test
  SOURCES grid_test.cc driver_test.cc
  DEPS rb::ablate rb::store rb::common)
