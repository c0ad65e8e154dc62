rb_test(render_test
  SOURCES render_test.cc annotate_test.cc
  DEPS rb::render)
