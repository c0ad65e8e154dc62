rb_test(plan_test
  SOURCES collision_world_test.cc planner_test.cc trajectory_test.cc
  DEPS rb::plan)
