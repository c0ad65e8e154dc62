# Google Benchmark programs (benchmarks are not tests).
add_executable(bench_render bench_render.cc)
target_compile_options(bench_render PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_render PRIVATE rb::sim rb::render PkgConfig::OSMESA
                      benchmark::benchmark)
target_compile_definitions(bench_render PRIVATE RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(bench_motion bench_motion.cc)
target_compile_options(bench_motion PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_motion PRIVATE rb::skills rb::grasp rb::plan rb::sim
                      benchmark::benchmark)
set_target_properties(bench_motion PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# the motion ceiling: right-arm regrasps of the standing piece and the tool pick / hand-over /
# return matrix, failures counted by cause (a plain program: counts over seeds, not timings)
add_executable(bench_ceiling bench_ceiling.cc)
target_compile_options(bench_ceiling PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_ceiling PRIVATE rb::skills rb::grasp rb::sim)
set_target_properties(bench_ceiling PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# hybrid against full physics: the same regrasps and tool skills both ways, judged outcomes
# compared (agreement), and the time each mode took (a plain program)
add_executable(bench_physics bench_physics.cc)
target_compile_options(bench_physics PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_physics PRIVATE rb::skills rb::grasp rb::sim)
set_target_properties(bench_physics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# the grip against the commanded force: slip and pad force under the worker's action over the
# gripper's force range, both arms (a plain program: deterministic numbers, a Markdown table)
add_executable(bench_grip bench_grip.cc)
target_compile_options(bench_grip PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_grip PRIVATE rb::skills rb::sim)
set_target_properties(bench_grip PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# latency-bound throughput against a loopback server that answers after 1 s (--jobs 1, 4, 16)
pkg_check_modules(RB_BENCH_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(bench_throughput bench_throughput.cc)
target_compile_options(bench_throughput PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_throughput PRIVATE rb::ablate rb::loop rb::vlm rb::vlm_loopback
                      PkgConfig::RB_BENCH_HTTPLIB
                      benchmark::benchmark)
target_compile_definitions(bench_throughput PRIVATE RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_throughput PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/bench)

# one complete synthetic action step in the MuJoCo cell (target <= 0.3 s median on 2 cores)
find_package(SQLite3 REQUIRED)
add_executable(bench_step bench_step.cc)
target_compile_options(bench_step PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_step PRIVATE rb::ablate rb::loop rb::vlm SQLite::SQLite3
                      benchmark::benchmark)
target_compile_definitions(bench_step PRIVATE RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_step PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# client overhead per call: the libcurl path against a loopback server, the synthetic client,
# the parser and the cassette key
add_executable(bench_vlm bench_vlm.cc)
target_compile_options(bench_vlm PRIVATE ${RB_WARNINGS})
target_link_libraries(bench_vlm PRIVATE rb::vlm rb::vlm_loopback PkgConfig::RB_BENCH_HTTPLIB benchmark::benchmark)
target_compile_definitions(bench_vlm PRIVATE RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_vlm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
