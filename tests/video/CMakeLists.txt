rb_test(video_test
  SOURCES webm_test.cc motion_test.cc
  DEPS rb::video rb::sim)

# the CLI end to end: a small run, `video` on a failed attempt (and on a tampered run: refused),
# `execute --video`, `report --videos` in headless Chromium
if(TARGET replanbench)
  add_test(NAME video_cli
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/video_cli.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(video_cli PROPERTIES TIMEOUT 240)
  # cmake --install to a temporary prefix; the oracle on one table3 scenario with the source
  # tree out of reach
  add_test(NAME install_prefix
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_prefix PROPERTIES TIMEOUT 240)
endif()
