rb_test(skills_test
  SOURCES executor_test.cc grip_test.cc judge_test.cc motion_test.cc stops_test.cc tracking_test.cc
          transit_test.cc
  DEPS rb::skills rb::grasp rb::sim)
# the skills' internal headers (src/skills/*.h)
target_include_directories(skills_test PRIVATE ${PROJECT_SOURCE_DIR}/src/skills)
