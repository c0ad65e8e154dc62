rb_test(report_test
  SOURCES stats_test.cc table_test.cc report_test.cc calibration_test.cc causes_test.cc
          checks_test.cc sweep_test.cc
  DEPS rb::report rb::store)
