rb_test(loop_test
  SOURCES algorithm_test.cc context_test.cc scenario_test.cc
  DEPS rb::loop)
