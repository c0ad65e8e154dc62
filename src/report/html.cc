// report.html: one self-contained file (inline CSS, charts and images as data URLs).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "replanbench/common/hash.h"
#include "replanbench/common/image.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/report/checks.h"
#include "replanbench/report/completeness.h"
#include "replanbench/report/report.h"
#include "replanbench/report/sweep.h"

namespace replanbench::report {

namespace {

using store::CorrectionMode;
using store::Outcome;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* kCss = R"css(
body { font-family: "DejaVu Sans", Arial, sans-serif; margin: 24px; color: #222;
       max-width: 1400px; }
h1 { font-size: 24px; }
h2 { font-size: 19px; border-bottom: 1px solid #ccc; padding-bottom: 4px; margin-top: 32px; }
.banner { background: #fff4d6; border: 1px solid #e0b84c; padding: 10px 14px; margin: 12px 0; }
dl.prov { display: grid; grid-template-columns: max-content auto; gap: 2px 14px;
          font-size: 13px; }
dl.prov dt { font-weight: bold; }
dl.prov dd { margin: 0; font-family: monospace; word-break: break-all; }
table.rb-table { border-collapse: collapse; margin: 12px 0 4px 0; font-size: 13px; }
table.rb-table caption { text-align: left; font-weight: bold; padding-bottom: 6px; }
table.rb-table th, table.rb-table td { border-top: 1px solid #ddd; padding: 4px 8px;
                                       text-align: center; }
table.rb-table thead tr:first-child th { border-top: 2px solid #222; }
table.rb-table thead tr:last-child th { border-bottom: 1px solid #222; }
table.rb-table tbody tr:last-child td { border-bottom: 2px solid #222; }
table.rb-table tr.rule td { border-top: 1px solid #222; }
table.rb-table td.l { text-align: left; }
p.note { font-size: 12px; color: #555; margin: 2px 0; max-width: 1100px; }
figure { display: inline-block; margin: 8px 16px 8px 0; }
img.chart { width: 640px; border: 1px solid #eee; }
article.episode { border: 1px solid #ccc; border-radius: 6px; padding: 8px 12px; margin: 14px 0; }
article.episode h3 { font-size: 15px; margin: 4px 0; font-family: monospace; }
.ok { color: #1a7f37; font-weight: bold; }
.bad { color: #c62828; font-weight: bold; }
.infra { color: #8a6d00; font-weight: bold; }
div.step { border-left: 3px solid #999; margin: 8px 0 8px 4px; padding-left: 10px; }
div.attempt { display: flex; gap: 12px; align-items: flex-start; margin: 6px 0; padding: 6px;
              background: #fafafa; }
div.shots { display: flex; gap: 6px; }
div.shots figure { margin: 0; }
div.shots figcaption { font-size: 11px; color: #666; }
img.shot { width: 240px; border: 1px solid #bbb; }
video.motion { border: 1px solid #bbb; background: #000; }
img.strip { max-width: 100%; }
div.verdicts { font-size: 13px; }
div.verdicts p { margin: 2px 0; }
.reason { color: #444; font-style: italic; }
)css";

const char* kScript = R"js(
window.addEventListener('load', function () {
  // a motion strip inside a <video> is its fallback, drawn only where the video cannot play
  var imgs = Array.prototype.slice.call(document.images).filter(function (i) {
    return !i.closest('video');
  });
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  document.body.setAttribute('data-images-total', String(imgs.length));
  document.body.setAttribute('data-images-rendered', String(ok.length));
  var sweep = ok.filter(function (i) { return i.classList.contains('sweep-chart'); });
  document.body.setAttribute('data-sweep-charts', String(sweep.length));
  var tables = document.querySelectorAll('table.rb-table');
  var rows = 0;
  tables.forEach(function (t) {
    if (t.getBoundingClientRect().height > 0) rows += t.rows.length;
  });
  document.body.setAttribute('data-tables', String(tables.length));
  document.body.setAttribute('data-table-rows', String(rows));
  CheckVideos();
});

// Each timeline video: playable when it has a duration and its first and last frames differ
// (data-videos-total, -checked, -playable on the body; a browser that will not let a page read
// a local video's pixels leaves them unchecked).
function CheckVideos() {
  var videos = Array.prototype.slice.call(document.querySelectorAll('video.motion'));
  var checked = 0, playable = 0;
  document.body.setAttribute('data-videos-total', String(videos.length));
  function Done(ok) {
    checked += 1;
    if (ok) playable += 1;
    document.body.setAttribute('data-videos-checked', String(checked));
    document.body.setAttribute('data-videos-playable', String(playable));
  }
  function Pixels(v) {
    var c = document.createElement('canvas');
    c.width = 32;
    c.height = 24;
    var g = c.getContext('2d');
    g.drawImage(v, 0, 0, 32, 24);
    return g.getImageData(0, 0, 32, 24).data;
  }
  videos.forEach(function (v) {
    var first = null, finished = false;
    function Finish(ok) { if (!finished) { finished = true; Done(ok); } }
    v.addEventListener('error', function () { Finish(false); });
    v.addEventListener('seeked', function () {
      try {
        if (first === null) {
          first = Pixels(v);
          v.currentTime = Math.max(0, v.duration - 0.01);
          return;
        }
        var last = Pixels(v), differ = 0;
        for (var i = 0; i < last.length; i += 4) {
          if (Math.abs(last[i] - first[i]) + Math.abs(last[i + 1] - first[i + 1]) > 24) differ++;
        }
        v.setAttribute('data-differing-pixels', String(differ));
        Finish(v.duration > 0 && differ > 0);
      } catch (e) {
        v.setAttribute('data-check-error', String(e));
        Finish(false);
      }
    });
    function Start() {
      v.setAttribute('data-duration', String(v.duration));
      v.currentTime = 0.001;
    }
    if (v.readyState >= 2) Start(); else v.addEventListener('loadeddata', Start);
  });
}
)js";

std::string Esc(const std::string& s) { return EscapeHtml(s); }

std::string DataUrl(const std::string& mime, const std::string& bytes) {
  return "data:" + mime + ";base64," +
         Base64Encode(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
}

// Area-average downscale to `width` (no-op when the image is narrower).
Image Downscale(const Image& in, int width) {
  if (in.width <= width || width <= 0) return in;
  const int height =
      std::max(1, static_cast<int>(std::lround(double(in.height) * width / in.width)));
  Image out(width, height, in.channels);
  const double sx = double(in.width) / width, sy = double(in.height) / height;
  for (int y = 0; y < height; ++y) {
    const int y0 = static_cast<int>(y * sy), y1 = std::max(y0 + 1, static_cast<int>((y + 1) * sy));
    for (int x = 0; x < width; ++x) {
      const int x0 = static_cast<int>(x * sx),
                x1 = std::max(x0 + 1, static_cast<int>((x + 1) * sx));
      for (int c = 0; c < in.channels; ++c) {
        double sum = 0;
        int n = 0;
        for (int yy = y0; yy < std::min(y1, in.height); ++yy) {
          for (int xx = x0; xx < std::min(x1, in.width); ++xx) {
            sum += in.At(xx, yy)[c];
            ++n;
          }
        }
        out.At(x, y)[c] = static_cast<std::uint8_t>(std::lround(sum / std::max(1, n)));
      }
    }
  }
  return out;
}

class ImageInliner {
 public:
  ImageInliner(std::filesystem::path dir, int width) : dir_(std::move(dir)), width_(width) {}

  // An <img> for the stored image, or a placeholder when the file is missing or unreadable.
  std::string Tag(const std::optional<store::ImageRef>& image, const std::string& label) {
    if (!image) return "";
    const std::string& sha = image->sha256;
    auto it = cache_.find(sha);
    if (it == cache_.end()) {
      std::string url;
      auto img = ReadPng(dir_ / "images" / (sha + ".png"));
      if (img) {
        const auto png = EncodePng(Downscale(*img, width_));
        url = DataUrl("image/png", std::string(png.begin(), png.end()));
      }
      it = cache_.emplace(sha, url).first;
    }
    std::string body =
        it->second.empty()
            ? "<div class=\"missing\">image " + Esc(sha.substr(0, 12)) + " missing</div>"
            : "<img class=\"shot\" alt=\"" + Esc(label) + "\" src=\"" + it->second + "\">";
    return "<figure>" + body + "<figcaption>" + Esc(label) + " " + Esc(sha.substr(0, 8)) +
           "</figcaption></figure>";
  }

 private:
  std::filesystem::path dir_;
  int width_;
  std::map<std::string, std::string> cache_;
};

std::string OutcomeSpan(Outcome o) {
  const char* cls = o == Outcome::kSuccess ? "ok" : o == Outcome::kInfraError ? "infra" : "bad";
  return std::string("<span class=\"") + cls + "\">" + store::OutcomeName(o) + "</span>";
}

std::string Tri(const std::optional<bool>& v) {
  if (!v) return "n/a";
  return *v ? "<span class=\"ok\">yes</span>" : "<span class=\"bad\">no</span>";
}

std::string Chart(const BarChart& chart, const std::string& caption) {
  const std::string svg = RenderBarChartSvg(chart);
  return "<figure><img class=\"chart\" alt=\"" + Esc(chart.title) + "\" src=\"" +
         DataUrl("image/svg+xml", svg) + "\"><figcaption>" + Esc(caption) +
         "</figcaption></figure>\n";
}

std::string VlmLabel(const std::string& vlm, bool synthetic) {
  const VlmSpecName spec = SplitVlmSpec(vlm);
  // the built-in perfect model: the ceiling
  if (spec.kind == VlmSpecKind::kOracle) return "oracle [oracle]";
  // the built-in pixel agent: a classical perception baseline, not a model
  if (spec.kind == VlmSpecKind::kPixel) return "pixel [pixel]";
  const std::string& name = spec.profile;
  return synthetic ? name + " [synthetic]" : name;
}

std::string Charts(const RunData& raw) {
  const RunData run = Rescore(raw, Scoring::kEpisodeEnds);
  std::ostringstream out;
  const auto cells = ComputeCellMetrics(run);
  // Table 3: groups = correction rows, series = VLM configurations
  const CorrectionMode rows[] = {CorrectionMode::kNone, CorrectionMode::kExternal,
                                 CorrectionMode::kInternal, CorrectionMode::kFull};
  std::vector<std::string> vlms;
  std::map<std::string, bool> synthetic;
  for (const CellMetrics& m : cells) {
    if (m.key.scenario_set != "table3") continue;
    if (std::find(vlms.begin(), vlms.end(), m.key.vlm_config) == vlms.end()) {
      vlms.push_back(m.key.vlm_config);
    }
    synthetic[m.key.vlm_config] = synthetic[m.key.vlm_config] || m.synthetic;
  }
  // the paper's column order
  auto order = [](const std::string& v) {
    const std::string c = PaperColumn(v);
    return c == "o4-mini" ? 0 : c == "5.4-mini (medium)" ? 1 : c == "5.4-mini (none)" ? 2 : 3;
  };
  std::stable_sort(vlms.begin(), vlms.end(),
                   [&](const std::string& a, const std::string& b) { return order(a) < order(b); });
  for (int metric = 0; metric < 2 && !vlms.empty(); ++metric) {
    BarChart chart;
    chart.title = metric == 0 ? "Table 3: Task Success" : "Table 3: Selection Success";
    chart.y_label = "success (%), 95% CI";
    for (CorrectionMode m : rows) chart.groups.push_back(Table3RowLabel(m));
    for (const std::string& vlm : vlms) {
      BarSeries s;
      s.name = VlmLabel(vlm, synthetic[vlm]);
      for (CorrectionMode mode : rows) {
        const CellMetrics* found = nullptr;
        for (const CellMetrics& m : cells) {
          if (m.key.scenario_set == "table3" && m.key.vlm_config == vlm &&
              m.key.corrections == mode && m.key.variant == "paper") {
            found = &m;
          }
        }
        if (!found) {
          for (const CellMetrics& m : cells) {
            if (m.key.scenario_set == "table3" && m.key.vlm_config == vlm &&
                m.key.corrections == mode && !found) {
              found = &m;
            }
          }
        }
        const ClusteredProportion* cp =
            found ? (metric == 0 ? &found->task : &found->selection) : nullptr;
        if (!cp || cp->n == 0) {
          s.value.push_back(kNaN);
          s.lo.push_back(kNaN);
          s.hi.push_back(kNaN);
        } else {
          s.value.push_back(100 * cp->p);
          s.lo.push_back(100 * cp->ci.lo);
          s.hi.push_back(100 * cp->ci.hi);
        }
      }
      chart.series.push_back(s);
    }
    out << Chart(chart, chart.title +
                            " per correction configuration; whiskers: clustered "
                            "Wilson 95% intervals.");
  }
  // Table 1: one bar per cell, Task Success
  {
    BarChart chart;
    chart.title = "Table 1: Task Success";
    chart.y_label = "success (%), 95% CI";
    BarSeries s;
    s.name = "Task Success";
    for (const CellMetrics& m : cells) {
      if (m.key.scenario_set != "table1") continue;
      chart.groups.push_back(VlmLabel(m.key.vlm_config, m.synthetic) + ", " +
                             store::CorrectionModeName(m.key.corrections));
      s.value.push_back(100 * m.task.p);
      s.lo.push_back(100 * m.task.ci.lo);
      s.hi.push_back(100 * m.task.ci.hi);
    }
    if (!chart.groups.empty()) {
      chart.series.push_back(s);
      out << Chart(chart, chart.title +
                              " (all categories); whiskers: clustered Wilson 95% "
                              "intervals.");
    }
  }
  // adversarial: detection rate per checker, one series per VLM configuration
  const auto detection = ComputeDetection(run);
  if (!detection.empty()) {
    BarChart chart;
    chart.title = "Adversarial inputs: detection rate";
    chart.y_label = "detected (%), 95% CI";
    chart.groups = {"Internal Correction Model", "External Correction Model"};
    for (const DetectionRow& r : detection) {
      BarSeries s;
      s.name = VlmLabel(r.vlm_config, r.synthetic);
      for (const ClusteredProportion* cp : {&r.internal, &r.external}) {
        s.value.push_back(cp->n ? 100 * cp->p : kNaN);
        s.lo.push_back(cp->n ? 100 * cp->ci.lo : kNaN);
        s.hi.push_back(cp->n ? 100 * cp->ci.hi : kNaN);
      }
      chart.series.push_back(s);
    }
    out << Chart(chart, chart.title + "; whiskers: clustered Wilson 95% intervals.");
  }
  return out.str();
}

int EpisodePriority(const EpisodeRow& e) {
  int score = 0;
  for (const StepRow& s : e.steps) {
    if (!StepTaskSuccess(s)) score = std::max(score, 2);
    if (s.internal_rejections + s.external_rejections > 0) score = std::max(score, 1);
  }
  return score;
}

// the timeline's episodes: failures and corrections first
std::vector<const EpisodeRow*> TimelineOrder(const RunData& run) {
  std::vector<const EpisodeRow*> order;
  for (const EpisodeRow& e : run.episodes) order.push_back(&e);
  std::stable_sort(order.begin(), order.end(), [](const EpisodeRow* a, const EpisodeRow* b) {
    return EpisodePriority(*a) > EpisodePriority(*b);
  });
  return order;
}

// the attempt's video (its motion strip inside, shown where the video cannot play)
std::string MediaTag(const ReportOptions& options, const std::string& episode, int step,
                     int attempt) {
  const auto it = options.media.find(AttemptMediaKey(episode, step, attempt));
  if (it == options.media.end() || it->second.video.empty()) return "";
  const AttemptMedia& m = it->second;
  const std::string strip =
      m.strip.empty() ? "motion video"
                      : "<img class=\"strip\" alt=\"motion strip\" src=\"" + Esc(m.strip) + "\">";
  return "<figure><video class=\"motion\" controls muted loop preload=\"auto\" width=\"" +
         std::to_string(options.thumbnail_width) + "\" src=\"" + Esc(m.video) + "\">" + strip +
         "</video><figcaption>motion (replayed)</figcaption></figure>";
}

std::string Timeline(const RunData& run, const ReportOptions& options) {
  std::ostringstream out;
  const std::vector<const EpisodeRow*> order = TimelineOrder(run);
  const int shown = std::min<int>(static_cast<int>(order.size()), options.max_timeline_episodes);
  out << "<p>" << shown << " of " << order.size()
      << " episodes, failures and corrections first (--max-timeline-episodes sets the "
         "limit).</p>\n";
  ImageInliner images(run.dir, options.thumbnail_width);
  for (int i = 0; i < shown; ++i) {
    const EpisodeRow& e = *order[i];
    const ConfigRow& c = run.configs.at(e.config_key);
    out << "<article class=\"episode\"><h3>" << Esc(e.key) << "</h3>\n<p>"
        << Esc(VlmLabel(c.vlm_config, c.synthetic)) << " · corrections "
        << store::CorrectionModeName(c.corrections) << " · " << Esc(e.task) << " · arm "
        << Esc(e.arm.empty() ? "-" : e.arm) << " · outcome " << OutcomeSpan(e.outcome);
    if (!e.error.empty()) out << " · error " << Esc(e.error);
    out << "</p>\n";
    for (const StepRow& s : e.steps) {
      out << "<div class=\"step\"><p><b>Step " << s.step_index << "</b> “" << Esc(s.instruction)
          << "” (" << Esc(s.category) << ") → " << OutcomeSpan(s.outcome) << " · judge: task "
          << Tri(s.judge_task_success) << ", selection " << Tri(s.judge_selection_valid)
          << "</p>\n";
      if (!s.error.empty()) out << "<p class=\"infra\">" << Esc(s.error) << "</p>\n";
      for (const AttemptRow& a : s.attempts) {
        out << "<div class=\"attempt\"><div class=\"shots\">"
            << images.Tag(a.before_image, "before") << images.Tag(a.after_image, "after")
            << MediaTag(options, e.key, s.step_index, a.attempt_index)
            << "</div><div class=\"verdicts\">\n<p><b>Attempt " << a.attempt_index
            << "</b>: selection " << Esc(nlohmann::json(a.selection).dump())
            << (a.format_valid ? "" : " <span class=\"bad\">(format invalid)</span>") << "</p>\n";
        if (!a.selection_reason.empty()) {
          out << "<p class=\"reason\">" << Esc(a.selection_reason) << "</p>\n";
        }
        out << "<p>internal: <b>" << store::InternalVerdictName(a.internal_verdict) << "</b>";
        if (!a.internal_reason.empty()) {
          out << " <span class=\"reason\">" << Esc(a.internal_reason) << "</span>";
        }
        out << "</p>\n<p>executed: " << (a.executed ? "yes" : "no") << " · external: <b>"
            << store::ExternalVerdictName(a.external_verdict) << "</b>";
        if (!a.external_reason.empty()) {
          out << " <span class=\"reason\">" << Esc(a.external_reason) << "</span>";
        }
        out << "</p>\n<p>judge: task " << Tri(a.judge_task_success) << ", selection "
            << Tri(a.judge_selection_valid) << " · truth: selection consistent "
            << Tri(a.truth_selection_consistent) << ", execution succeeded "
            << Tri(a.truth_execution_succeeded) << "</p>\n";
        for (const CallRow& call : a.calls) {
          out << "<p style=\"font-size:11px;color:#666\">" << Esc(call.role) << " · "
              << Esc(call.model_id) << " · " << (call.latency_modelled ? "modelled " : "measured ")
              << std::to_string(call.latency_s).substr(0, 5) << " s · " << Esc(call.outcome_class)
              << "</p>\n";
        }
        if (!a.error.empty()) out << "<p class=\"infra\">" << Esc(a.error) << "</p>\n";
        if (!a.physics_warnings.empty()) {
          out << "<p class=\"infra\">physics warnings: "
              << Esc(nlohmann::json(a.physics_warnings).dump()) << "</p>\n";
        }
        out << "</div></div>\n";
      }
      out << "</div>\n";
    }
    out << "</article>\n";
  }
  return out.str();
}

// A banner when MuJoCo's physics warned in any attempt, naming the cells (checks.h).
std::string PhysicsBanner(const RunData& run) {
  const std::vector<CellChecks> cells = ComputeCellChecks(run);
  const int warned = WarnedAttempts(cells);
  if (warned == 0) return "";
  std::ostringstream out;
  out << "<div class=\"banner\" id=\"physics-banner\"><b>Physics warnings.</b> MuJoCo warned "
         "in "
      << warned << " attempt" << (warned == 1 ? "" : "s") << " of this run:";
  for (const CellChecks& c : cells) {
    if (!c.warned_attempts) continue;
    out << " " << Esc(VlmLabel(c.key.vlm_config, c.synthetic)) << " " << Esc(c.key.scenario_set)
        << " " << store::CorrectionModeName(c.key.corrections) << " " << c.warned_attempts << ";";
  }
  out << " the harness_checks table counts them by kind, and the timeline shows them with their "
         "attempts.</div>\n";
  return out.str();
}

// A banner when episodes are incomplete or missing, with the counts per configuration.
std::string CompletenessBanner(const RunData& run) {
  const Completeness c = CheckCompleteness(run);
  if (c.Complete()) return "";
  std::ostringstream out;
  out << "<div class=\"banner incomplete\" id=\"incomplete-banner\"><b>INCOMPLETE RUN.</b> "
      << c.incomplete << " incomplete and " << c.missing
      << " missing episode(s), left out of every table; the cells they belong to are marked "
         "(incomplete):";
  for (const CellCompleteness& cell : c.cells) {
    out << " " << Esc(cell.config_key) << ": " << cell.complete << " complete, " << cell.incomplete
        << " incomplete, " << cell.missing << " missing;";
  }
  out << " resume the run to complete it.</div>\n";
  return out.str();
}

}  // namespace

std::string AttemptMediaKey(const std::string& episode, int step, int attempt) {
  return episode + "|" + std::to_string(step) + "|" + std::to_string(attempt);
}

std::vector<std::string> TimelineEpisodes(const RunData& run, const ReportOptions& options) {
  std::vector<std::string> keys;
  for (const EpisodeRow* e : TimelineOrder(run)) {
    if (static_cast<int>(keys.size()) >= options.max_timeline_episodes) break;
    keys.push_back(e->key);
  }
  return keys;
}

std::string RenderHtml(const RunData& run, const ReportTables& tables,
                       const ReportOptions& options) {
  std::ostringstream out;
  const std::string run_id = run.runs.empty() ? "(no run)" : run.runs.front().run_id;
  bool synthetic = false;
  for (const auto& [key, c] : run.configs) synthetic = synthetic || c.synthetic;
  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>replanbench "
         "report: "
      << Esc(run_id) << "</title>\n<style>" << kCss << "</style></head>\n<body>\n";
  out << "<h1>replanbench report</h1>\n" << CompletenessBanner(run);
  if (synthetic) {
    out << "<div class=\"banner\" id=\"synthetic-banner\"><b>Synthetic results.</b> Columns "
           "marked [synthetic] come from synthetic model profiles: simulated model behaviour "
           "calibrated to the paper, not measurements of a real model. Columns marked [oracle] are "
           "the harness's ceiling (a perfect selector reading only the prompt, ground-truth "
           "verifiers as checkers), not a model. Columns marked [pixel] are the built-in pixel "
           "agent: the same selector, a prompt-only Internal check and an External checker that "
           "reads only the images (classical OpenCV perception with the webcam's calibration), "
           "not a model.</div>\n";
  }
  out << PhysicsBanner(run);
  out << "<section id=\"provenance\"><h2>Run</h2><dl class=\"prov\">\n";
  for (const store::RunRecord& r : run.runs) {
    out << "<dt>run</dt><dd>" << Esc(r.run_id) << " (shard " << r.shard_index + 1 << "/"
        << r.shard_count << ")</dd><dt>created</dt><dd>" << Esc(r.created_utc)
        << "</dd><dt>git revision</dt><dd>" << Esc(r.git_revision) << "</dd><dt>grid hash</dt><dd>"
        << Esc(r.grid_hash) << "</dd><dt>provenance</dt><dd>" << Esc(r.provenance_json)
        << "</dd>\n";
  }
  out << "<dt>episodes</dt><dd>" << run.episodes.size() << " complete, " << run.incomplete_episodes
      << " incomplete (left out)</dd></dl></section>\n";
  out << "<section id=\"charts\"><h2>Charts</h2>\n" << Charts(run) << "</section>\n";
  out << SweepSectionHtml(run);
  out << "<section id=\"tables\"><h2>Tables</h2>\n";
  for (const Table* t : tables.All()) out << ToHtml(*t) << "\n";
  out << "</section>\n<section id=\"timeline\"><h2>Episode timeline</h2>\n"
      << Timeline(run, options) << "</section>\n";
  out << "<script>" << kScript << "</script>\n</body></html>\n";
  return out.str();
}

}  // namespace replanbench::report
