# One line per subcommand group (a source list and the modules it links), so that adding a
# subcommand is adding a line.
add_executable(replanbench main.cc)
target_compile_options(replanbench PRIVATE ${RB_WARNINGS})
set_target_properties(replanbench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(replanbench PRIVATE rb::common CLI11::CLI11)
target_compile_definitions(replanbench PRIVATE RB_HAVE_RENDER)

target_sources(replanbench PRIVATE cmd_version.cc)
target_sources(replanbench PRIVATE cmd_info.cc cmd_render.cc)
target_link_libraries(replanbench PRIVATE rb::sim rb::render)
target_sources(replanbench PRIVATE cmd_candidates.cc cmd_execute.cc)
target_link_libraries(replanbench PRIVATE rb::grasp rb::skills)
target_sources(replanbench PRIVATE cmd_run.cc)
target_link_libraries(replanbench PRIVATE rb::loop)
