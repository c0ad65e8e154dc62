# rb::ompl carries OMPL_LIBRARIES, which names the unversioned boost .so files that only the
# boost -dev packages install (absent on this machine). libompl.so records its boost libraries
# itself, so link OMPL's own library and include directory only.
list(GET OMPL_LIBRARIES 0 RB_OMPL_LIBRARY)
rb_module(plan
  SOURCES
    collision_world.cc
    planner.cc
  PUBLIC_DEPS
    rb::common
    rb::robot
    mujoco::mujoco
  PRIVATE_DEPS
    fcl
    ${RB_OMPL_LIBRARY}
)
target_include_directories(rb_plan SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
