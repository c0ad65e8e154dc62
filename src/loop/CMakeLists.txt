rb_module(loop
  SOURCES
    algorithm.cc
    context.cc
    options.cc
  PUBLIC_DEPS
    rb::common
)
