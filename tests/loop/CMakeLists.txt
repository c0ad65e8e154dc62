rb_test(loop_test
  SOURCES adversarial_test.cc algorithm_test.cc certify_test.cc context_test.cc scenario_test.cc
          kinematic_environment_test.cc judge_rules_test.cc options_test.cc resume_test.cc
          vlm_models_test.cc
  DEPS rb::loop)
rb_test(loop_runner_test
  SOURCES episode_runner_test.cc
  DEPS rb::loop)
# the SIGKILL test drives the CLI
add_dependencies(loop_runner_test replanbench)
# the simulated cell end to end (slow: grasp funnel and a regrasp in MuJoCo)
rb_test(loop_mujoco_test
  SOURCES mujoco_environment_test.cc
  DEPS rb::loop
  LABELS slow)
# the committed scenario library is what scripts/gen_scenarios.py writes
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME loop_scenarios_up_to_date
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/gen_scenarios.py --check)
endif()
# the committed library certified in the MuJoCo cell for the committed grids' seeds (the funnel
# of every fixation episode plus the kinematic successor of the oracle's choices; certify.h)
if(TARGET replanbench)
  add_test(NAME loop_certify_mujoco COMMAND replanbench certify --env mujoco --quiet)
  set_tests_properties(loop_certify_mujoco PROPERTIES LABELS certify)
endif()
