# rb_module(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One static library per module: target rb_<name>, alias rb::<name>; public headers are under
# include/replanbench/<name>/.
function(rb_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(rb_${name} STATIC ${ARG_SOURCES})
  add_library(rb::${name} ALIAS rb_${name})
  target_include_directories(rb_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_compile_options(rb_${name} PRIVATE ${RB_WARNINGS})
  target_link_libraries(rb_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# rb_test(NAME SOURCES ... DEPS ...): a GoogleTest executable registered with CTest.
function(rb_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${RB_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    RB_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
