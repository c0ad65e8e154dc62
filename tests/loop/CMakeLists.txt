rb_test(loop_test
  SOURCES adversarial_test.cc algorithm_test.cc context_test.cc environment_test.cc failure_test.cc
          options_test.cc recorder_test.cc resume_test.cc run_record_test.cc scenario_test.cc
          vlm_models_test.cc
  DEPS rb::loop rb::env)
rb_test(loop_runner_test
  SOURCES episode_runner_test.cc grip_runner_test.cc
  DEPS rb::loop rb::env)
# the SIGKILL test drives the CLI
add_dependencies(loop_runner_test replanbench)
# the committed scenario library is what scripts/gen_scenarios.py writes
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME loop_scenarios_up_to_date
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/gen_scenarios.py --check)
endif()
