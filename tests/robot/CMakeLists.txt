rb_test(robot_test
  SOURCES arm_test.cc
  DEPS rb::robot)
