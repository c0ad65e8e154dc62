add_library(rb_store_fixture STATIC store_fixture.cc)
target_compile_options(rb_store_fixture PRIVATE ${RB_WARNINGS})
target_include_directories(rb_store_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_store_fixture PUBLIC rb::store GTest::gtest)

rb_test(store_test
  SOURCES store_test.cc export_test.cc reader_test.cc records_test.cc schema_test.cc
          sqlite_test.cc store_resume_test.cc decode_test.cc
  DEPS rb::store rb_store_fixture)
# the decoders are private to the store: their test reads src/store/decode.h
target_include_directories(store_test PRIVATE ${PROJECT_SOURCE_DIR}/src/store)
