rb_test(vlm_test
  SOURCES
    answer_test.cc
    cassette_test.cc
    config_test.cc
    http_test.cc
    prompts_test.cc
    synthetic_test.cc
    wire_test.cc
  DEPS rb::vlm)
target_compile_definitions(vlm_test PRIVATE RB_VLM_TEST=1)

# the OpenAPI validation shells out to python3; kept in its own binary so it can be run alone
rb_test(vlm_spec_test SOURCES spec_test.cc DEPS rb::vlm)
