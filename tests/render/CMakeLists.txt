rb_test(render_test
  SOURCES renderer_test.cc annotate_test.cc scene_edits_test.cc
  DEPS rb::render)
