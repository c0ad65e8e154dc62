add_executable(replanbench
  main.cc
  cmd_version.cc
  cmd_report.cc
  cmd_export.cc
)
target_compile_options(replanbench PRIVATE ${RB_WARNINGS})
target_link_libraries(replanbench PRIVATE rb::common CLI11::CLI11)
target_link_libraries(replanbench PRIVATE rb::store rb::report)
set_target_properties(replanbench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
