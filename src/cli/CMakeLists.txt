add_executable(replanbench
  main.cc
  cmd_version.cc
  cmd_info.cc
  cmd_render.cc
  cmd_candidates.cc
  cmd_execute.cc
)
target_compile_options(replanbench PRIVATE ${RB_WARNINGS})
target_link_libraries(replanbench PRIVATE rb::common CLI11::CLI11)
target_link_libraries(replanbench PRIVATE rb::sim rb::render)
target_link_libraries(replanbench PRIVATE rb::grasp rb::sim rb::skills)
target_compile_definitions(replanbench PRIVATE RB_HAVE_RENDER)
set_target_properties(replanbench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
