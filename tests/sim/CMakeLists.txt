rb_test(sim_test
  SOURCES
    fk_test.cc
    frames_test.cc
    cell_test.cc
    sim_test.cc
  DEPS rb::sim)
