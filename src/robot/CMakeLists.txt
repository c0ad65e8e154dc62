rb_module(robot
  SOURCES
    arm.cc
  PUBLIC_DEPS
    rb::common
    mujoco::mujoco
    Eigen3::Eigen
)
