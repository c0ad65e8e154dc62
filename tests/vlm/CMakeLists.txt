rb_test(vlm_test
  SOURCES
    answer_test.cc
    cassette_test.cc
    client_test.cc
    config_test.cc
    grip_test.cc
    http_backend_test.cc
    lexicon_test.cc
    loopback_server_test.cc
    perfect_model_test.cc
    pixel_model_test.cc
    prompts_test.cc
    synthetic_test.cc
    synthetic_profile_test.cc
    types_test.cc
    wire_test.cc
  DEPS rb::vlm rb::vlm_loopback
  LABELS vlm)
target_compile_definitions(vlm_test PRIVATE RB_VLM_TEST=1)
# loopback_server_test talks to the server with cpp-httplib's own client
target_link_libraries(vlm_test PRIVATE PkgConfig::RB_CPP_HTTPLIB)

# the OpenAPI validation shells out to python3; kept in its own binary so it can be run alone
rb_test(vlm_spec_test SOURCES spec_test.cc DEPS rb::vlm LABELS vlm)

# the CLI makes one synthetic call end to end
if(TARGET replanbench)
  add_test(NAME vlm_cli_ask
    COMMAND replanbench vlm ask --vlm synthetic:o4-mini --role select_fixation
            --instruction "Move a little more to the left"
            --candidates ${PROJECT_SOURCE_DIR}/tests/data/vlm/fixation_candidates.json --seed 3)
  set_tests_properties(vlm_cli_ask PROPERTIES LABELS vlm
    PASS_REGULAR_EXPRESSION "outcome +ok.*latency .*modelled, not slept")
endif()

# the throughput decorator (throttle.h)
rb_test(vlm_throttle_test SOURCES throttle_test.cc DEPS rb::vlm LABELS vlm)
