pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

rb_module(report
  SOURCES
    stats.cc
    table.cc
    metrics.cc
    causes.cc
    calibration.cc
    checks.cc
    sweep.cc
    grip.cc
    completeness.cc
    tables.cc
    paper_tables.cc
    comparison.cc
    diagnostics.cc
    external_fn.cc
    plot.cc
    html.cc
    report.cc
  PUBLIC_DEPS
    rb::common
    rb::store
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    PkgConfig::PLPLOT
)
