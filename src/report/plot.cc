// Bar and line charts with interval whiskers, drawn by PLplot's svg device into a temporary file.
#include <plplot.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <system_error>
#include <vector>

#include "replanbench/common/check.h"
#include "replanbench/report/report.h"
#include "replanbench/report/sweep.h"

namespace replanbench::report {

namespace {

// PLplot keeps process-wide state: one chart at a time.
std::mutex& PlplotMutex() {
  static std::mutex m;
  return m;
}

struct Rgb {
  int r, g, b;
};
constexpr Rgb kPalette[] = {{31, 119, 180},  {255, 127, 14}, {44, 160, 44},   {214, 39, 40},
                            {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {127, 127, 127}};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

// the svg file PLplot wrote, without its XML prolog so it can be inlined or data-URL encoded
std::string TakeSvg(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::error_code ec;
  std::filesystem::remove(file, ec);
  std::string svg = ss.str();
  if (const auto at = svg.find("<svg"); at != std::string::npos) svg = svg.substr(at);
  return svg;
}

std::filesystem::path ChartFile() {
  static std::atomic<unsigned> counter{0};
  return std::filesystem::temp_directory_path() /
         ("rb_chart_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".svg");
}

// A PLplot svg stream into `file` with the palette (1 = axes and text, 15 = grid, 2.. = series),
// the viewport from `bottom` up, x over [x_min, x_max] and y over [0, 105] with a grid line every
// 20 %. The caller holds PlplotMutex and ends the stream.
void OpenPercentChart(const std::filesystem::path& file, int width_px, int height_px, double bottom,
                      double x_min, double x_max) {
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev("svg");
  plsfnam(file.c_str());
  plspage(0, 0, width_px, height_px, 0, 0);
  plscolbg(255, 255, 255);
  plscol0a(1, 0, 0, 0, 1.0);         // axes and text
  plscol0a(15, 200, 200, 200, 1.0);  // grid
  for (int i = 0; i < kPaletteSize; ++i) {
    plscol0a(2 + i, kPalette[i].r, kPalette[i].g, kPalette[i].b, 1.0);
  }
  plinit();
  pladv(0);
  plvpor(0.08, 0.98, bottom, 0.86);
  plwind(x_min, x_max, 0, 105);
  plcol0(15);
  for (int y = 20; y <= 100; y += 20) {
    const PLFLT xs[2] = {x_min, x_max};
    const PLFLT ys[2] = {PLFLT(y), PLFLT(y)};
    plline(2, xs, ys);
  }
  plcol0(1);
}

}  // namespace

std::string RenderLineChartSvg(const LineChart& chart, int width_px, int height_px) {
  std::lock_guard<std::mutex> lock(PlplotMutex());
  const std::filesystem::path file = ChartFile();
  // the x range over every finite point, padded by 5 % (a single value gets +-1)
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  for (const LineSeries& s : chart.series) {
    for (double x : s.x) {
      if (!std::isfinite(x)) continue;
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
    }
  }
  if (!(x_min <= x_max)) x_min = 0, x_max = 1;
  const double pad = x_max > x_min ? 0.05 * (x_max - x_min) : 1.0;
  x_min -= pad;
  x_max += pad;
  const int series = static_cast<int>(chart.series.size());

  OpenPercentChart(file, width_px, height_px, 0.22, x_min, x_max);
  plschr(0, 0.8);
  plbox("bcnst", 0, 0, "bcnstv", 20, 2);
  plmtex("l", 3.2, 0.5, 0.5, chart.y_label.c_str());
  plmtex("b", 2.6, 0.5, 0.5, chart.x_label.c_str());
  plschr(0, 0.9);
  plmtex("t", 2.0, 0.5, 0.5, chart.title.c_str());
  // one line per series with its points and whiskers, offset a little so whiskers do not hide
  // each other
  for (int s = 0; s < series; ++s) {
    const LineSeries& ls = chart.series[s];
    const double shift = (s - 0.5 * (series - 1)) * 0.006 * (x_max - x_min);
    std::vector<PLFLT> xs, ys;
    for (std::size_t i = 0; i < ls.x.size() && i < ls.y.size(); ++i) {
      if (std::isnan(ls.y[i])) continue;
      xs.push_back(ls.x[i] + shift);
      ys.push_back(ls.y[i]);
    }
    plcol0(2 + s % kPaletteSize);
    plwidth(2.0);
    if (xs.size() > 1) plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
    plwidth(1.0);
    if (!xs.empty()) plpoin(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), 17);
    for (std::size_t i = 0; i < ls.x.size() && i < ls.lo.size() && i < ls.hi.size(); ++i) {
      if (std::isnan(ls.lo[i]) || std::isnan(ls.hi[i])) continue;
      const PLFLT xm = ls.x[i] + shift, lo = ls.lo[i], hi = ls.hi[i];
      plerry(1, &xm, &lo, &hi);
    }
  }
  // legend: a strip below the axis, one coloured box and name per series (names up to ~26
  // characters, Table 3's row labels)
  plvpor(0.02, 0.99, 0.0, 0.07);
  plwind(0, 1, 0, 1);
  plschr(0, 0.75);
  for (int s = 0; s < series; ++s) {
    const double x = double(s) / std::max(1, series) + 0.03;
    const PLFLT xs[4] = {x - 0.025, x - 0.005, x - 0.005, x - 0.025};
    const PLFLT ys[4] = {0.3, 0.3, 0.7, 0.7};
    plcol0(2 + s % kPaletteSize);
    plfill(4, xs, ys);
    plcol0(1);
    plptex(x, 0.5, 1, 0, 0, chart.series[s].name.c_str());
  }
  plend1();
  return TakeSvg(file);
}

std::string RenderBarChartSvg(const BarChart& chart, int width_px, int height_px) {
  std::lock_guard<std::mutex> lock(PlplotMutex());
  const std::filesystem::path file = ChartFile();
  const int groups = static_cast<int>(chart.groups.size());
  const int series = static_cast<int>(chart.series.size());
  const double x_max = std::max(1, groups);
  OpenPercentChart(file, width_px, height_px, 0.2, 0, x_max);
  plschr(0, 0.8);
  plbox("bc", 0, 0, "bcnstv", 20, 2);
  plmtex("l", 3.2, 0.5, 0.5, chart.y_label.c_str());
  plschr(0, 1.0);
  plmtex("t", 2.6, 0.5, 0.5, chart.title.c_str());
  // bars and whiskers
  const double slot = 0.8 / std::max(1, series);
  for (int s = 0; s < series; ++s) {
    const BarSeries& bs = chart.series[s];
    for (int g = 0; g < groups && g < static_cast<int>(bs.value.size()); ++g) {
      const double v = bs.value[g];
      if (std::isnan(v)) continue;
      const double x0 = g + 0.1 + s * slot + 0.05 * slot,
                   x1 = g + 0.1 + (s + 1) * slot - 0.05 * slot;
      const PLFLT xs[4] = {x0, x1, x1, x0};
      const PLFLT ys[4] = {0, 0, v, v};
      plcol0(2 + s % kPaletteSize);
      plfill(4, xs, ys);
      plcol0(1);
      if (g < static_cast<int>(bs.lo.size()) && g < static_cast<int>(bs.hi.size()) &&
          !std::isnan(bs.lo[g])) {
        const PLFLT xm = 0.5 * (x0 + x1), lo = bs.lo[g], hi = bs.hi[g];
        plwidth(1.5);
        plerry(1, &xm, &lo, &hi);
        plwidth(1.0);
      }
    }
  }
  // group labels under the axis
  plcol0(1);
  plschr(0, 0.75);
  for (int g = 0; g < groups; ++g) {
    plmtex("b", 1.6, (g + 0.5) / x_max, 0.5, chart.groups[g].c_str());
  }
  // legend: a strip below the axis labels, one coloured box and name per series
  plvpor(0.08, 0.98, 0.0, 0.07);
  plwind(0, 1, 0, 1);
  plschr(0, 0.8);
  for (int s = 0; s < series; ++s) {
    const double x = (s + 0.5) / std::max(1, series) - 0.08;
    const PLFLT xs[4] = {x - 0.025, x - 0.005, x - 0.005, x - 0.025};
    const PLFLT ys[4] = {0.3, 0.3, 0.7, 0.7};
    plcol0(2 + s % kPaletteSize);
    plfill(4, xs, ys);
    plcol0(1);
    plptex(x, 0.5, 1, 0, 0, chart.series[s].name.c_str());
  }
  plend1();
  return TakeSvg(file);
}

}  // namespace replanbench::report
