rb_test(sim_test
  SOURCES
    cell_test.cc
    data_pool_test.cc
    fk_test.cc
    frames_test.cc
    mujoco_guard_test.cc
    world_test.cc
  DEPS rb::sim)
