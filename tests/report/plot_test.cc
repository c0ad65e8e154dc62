// RenderBarChartSvg: an SVG document with the chart's title.
#include <gtest/gtest.h>

#include <cmath>

#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

TEST(PlotTest, ABarChartIsAnSvgDocument) {
  BarChart chart;
  chart.title = "Task Success";
  chart.y_label = "%";
  chart.groups = {"none", "full"};
  chart.series = {{"a", {50, NAN}, {40, NAN}, {60, NAN}}, {"b", {70, 90}, {60, 80}, {80, 95}}};
  const std::string svg = RenderBarChartSvg(chart, 400, 200);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

}  // namespace
}  // namespace replanbench::report
