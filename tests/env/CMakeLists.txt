rb_test(env_test
  SOURCES cell_render_test.cc certify_test.cc execution_failure_test.cc grip_rules_test.cc judge_rules_test.cc
          kinematic_environment_test.cc memo_test.cc registry_test.cc
  DEPS rb::env rb::render)
# the simulated cell end to end (slow: grasp funnel and a regrasp in MuJoCo; grip answers played)
rb_test(env_mujoco_test
  SOURCES mujoco_environment_test.cc mujoco_grip_test.cc
  DEPS rb::env
  LABELS slow)
# the visual factors drawn in the cell and stored with the External evidence (slow: played
# tool episodes)
rb_test(env_visual_test
  SOURCES visual_factors_test.cc
  DEPS rb::env rb::render
  LABELS slow)
# the committed library certified in the MuJoCo cell for the committed grids' seeds (the funnel
# of every fixation episode plus the kinematic successor of the oracle's choices; certify.h)
if(TARGET replanbench)
  add_test(NAME env_certify_mujoco COMMAND replanbench certify --env mujoco --quiet)
  set_tests_properties(env_certify_mujoco PROPERTIES LABELS certify)
endif()
