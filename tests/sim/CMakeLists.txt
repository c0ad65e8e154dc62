rb_test(sim_test
  SOURCES
    fk_test.cc
  DEPS rb::sim)
