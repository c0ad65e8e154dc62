rb_test(skills_test
  SOURCES skills_test.cc
  DEPS rb::skills rb::grasp rb::sim)
rb_test(stops_test
  SOURCES stops_test.cc
  DEPS rb::skills rb::grasp rb::sim)
target_include_directories(stops_test PRIVATE ${PROJECT_SOURCE_DIR}/src/skills)
