rb_test(report_test
  SOURCES stats_test.cc table_test.cc report_test.cc calibration_test.cc causes_test.cc
          checks_test.cc sweep_test.cc completeness_test.cc tables_test.cc
          paper_tables_test.cc comparison_test.cc diagnostics_test.cc html_test.cc metrics_test.cc
          plot_test.cc findings_test.cc funnel_test.cc
  DEPS rb::report rb::store)
