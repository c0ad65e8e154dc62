rb_test(skills_test
  SOURCES skills_test.cc
  DEPS rb::skills rb::grasp rb::sim)
