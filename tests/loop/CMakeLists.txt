rb_test(loop_test
  SOURCES algorithm_test.cc context_test.cc scenario_test.cc kinematic_environment_test.cc
  DEPS rb::loop)
rb_test(loop_runner_test
  SOURCES runner_test.cc
  DEPS rb::loop)
# the SIGKILL test drives the CLI
add_dependencies(loop_runner_test replanbench)
# the simulated cell end to end (slow: grasp funnel and a regrasp in MuJoCo)
rb_test(loop_mujoco_test
  SOURCES mujoco_environment_test.cc
  DEPS rb::loop
  LABELS slow)
