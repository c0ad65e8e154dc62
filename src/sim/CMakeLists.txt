rb_module(sim
  SOURCES
    mujoco_guard.cc
    world.cc
  PUBLIC_DEPS
    rb::common
    mujoco::mujoco
)
