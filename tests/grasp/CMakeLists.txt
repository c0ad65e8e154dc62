rb_test(grasp_test
  SOURCES candidates_test.cc candidates_json_test.cc tools_test.cc
  DEPS rb::grasp rb::sim)
