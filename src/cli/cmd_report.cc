#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "replanbench/ablate/workers.h"
#include "replanbench/common/hash.h"
#include "replanbench/report/completeness.h"
#include "replanbench/report/report.h"
#include "replanbench/store/reader.h"
#include "replanbench/store/store.h"
#include "replanbench/video/replay.h"
#include "replanbench/video/webm.h"

namespace replanbench::cli {

namespace {

struct ReportCommandOptions {
  std::string db;
  std::string out;
  report::ReportOptions report;
  bool quiet = false;
  bool videos = false;
  int jobs = 1;  // --videos: episodes replayed in parallel
  bool require_complete = false;
};

// --videos: every executed attempt of the timeline's episodes, replayed, as a WebM video and a
// motion strip under <out>/videos/, `jobs` episodes at a time (each worker with its own
// read-only handle on the database; the frames, strips and media entries do not depend on
// `jobs`). An episode whose replay
// does not end in the stored state gets no video (the error is printed): never a different
// motion.
void WriteTimelineMedia(store::Store& s, const std::filesystem::path& db,
                        const std::filesystem::path& out, int jobs,
                        report::ReportOptions* options) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  const report::RunData run = report::LoadRun(s);
  const store::StoredRun stored = store::ReadRun(s);
  fs::create_directories(out / "videos");
  const std::vector<std::string> keys = report::TimelineEpisodes(run, *options);
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  int videos = 0, failed = 0;
  ablate::RunWorkers(
      std::max(1, std::min<int>(jobs, static_cast<int>(keys.size()))),
      [&](int) {
        store::Store mine = store::Store::OpenReadOnly(db);
        for (std::size_t i = next++; i < keys.size() && !stop; i = next++) {
          const std::string& key = keys[i];
          video::ReplayRequest request;
          request.episode = key;
          const Result<std::vector<video::AttemptMotion>> motions =
              video::ReplayEpisode(mine, stored, request);
          if (!motions) {
            std::lock_guard<std::mutex> lock(mu);
            std::fprintf(stderr, "report: no video for %s: %s\n", key.c_str(),
                         motions.error().message.c_str());
            ++failed;
            continue;
          }
          const std::string stem = Sha256Hex(key).substr(0, 16);
          for (const video::AttemptMotion& m : *motions) {
            const std::string name =
                "videos/" + stem + "_s" + std::to_string(m.step) + "_a" + std::to_string(m.attempt);
            video::WebmWriter writer(out / (name + ".webm"), request.width, request.height,
                                     static_cast<int>(request.fps));
            for (const Image& f : m.frames) writer.Add(f);
            writer.Close();
            WritePng(video::MotionStrip(m.frames, 5, 160), out / (name + ".png"));
            std::lock_guard<std::mutex> lock(mu);
            options->media[report::AttemptMediaKey(key, m.step, m.attempt)] = {name + ".webm",
                                                                               name + ".png"};
            ++videos;
          }
        }
      },
      stop);
  const double s_taken =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("report: %d attempt videos in %s/videos (%d episodes without), %.1f s, %d job(s)\n",
              videos, out.string().c_str(), failed, s_taken, jobs);
}

Exit RunReport(ReportCommandOptions o) {
  store::Store s = store::Store::OpenReadOnly(o.db);
  if (o.jobs < 1) {
    throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(o.jobs));
  }
  if (o.videos) WriteTimelineMedia(s, o.db, o.out, o.jobs, &o.report);
  const auto files = report::WriteReport(s, o.out, o.report);
  const report::RunData run = report::LoadRun(s);
  const std::string incomplete = report::CompletenessMarkdown(run);
  if (!o.quiet) {
    std::optional<report::RunData> continue_run;
    if (!o.report.scoring_run.empty()) {
      store::Store other = store::Store::OpenReadOnly(o.report.scoring_run);
      continue_run = report::LoadRun(other);
    }
    const report::ReportTables tables =
        report::BuildTables(run, continue_run ? &*continue_run : nullptr);
    std::printf("%s\n%s\n%s\n", report::ToMarkdown(tables.table3).c_str(),
                report::ToMarkdown(tables.comparison).c_str(),
                report::ToMarkdown(tables.findings).c_str());
  }
  std::printf("%sreport: wrote %zu files to %s (open %s/report.html)\n", incomplete.c_str(),
              files.size(), o.out.c_str(), o.out.c_str());
  // a verdict on the run, as certify gives one
  return o.require_complete && !incomplete.empty() ? Exit::kFailed : Exit::kDone;
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  auto opts = std::make_shared<ReportCommandOptions>();
  auto* sub = app.add_subcommand(
      "report",
      "Rebuild the paper's tables (Table 1, Table 3, adversarial detection), the comparison "
      "with the paper's published values, metrics with clustered Wilson intervals, checker "
      "confusion matrices, latency, tokens, clustered paired tests, failure causes and a "
      "self-contained report.html from a results database. Reads only the database; reruns "
      "nothing. Results of synthetic models are labelled [synthetic].");
  sub->add_option("--db", opts->db, "run directory or its run.sqlite")->required();
  sub->add_option("--out", opts->out,
                  "folder for the tables (.md .csv .tex .json) and "
                  "report.html")
      ->required();
  sub->add_option("--max-timeline-episodes", opts->report.max_timeline_episodes,
                  "episodes shown in the HTML timeline, failures first")
      ->capture_default_str();
  sub->add_option("--thumbnail-width", opts->report.thumbnail_width,
                  "width in pixels of the inlined before/after images")
      ->capture_default_str();
  sub->add_option("--scoring-run", opts->report.scoring_run,
                  "a run of the Table 3 grid played with loop.after_failure continue "
                  "(grids/table3_continue.json): table3_scoring's Episode continues column "
                  "comes from it");
  sub->add_flag("--quiet", opts->quiet, "do not print Table 3 and the paper comparison");
  sub->add_flag("--videos", opts->videos,
                "replay the timeline's episodes and play each executed attempt's motion in "
                "report.html (videos/*.webm beside it; motion strips in report.md)");
  sub->add_option("--jobs,-j", opts->jobs, "--videos: episodes replayed in parallel threads")
      ->capture_default_str();
  sub->add_flag("--require-complete", opts->require_complete,
                "exit 1 when the run has incomplete or missing episodes (the report is still "
                "written, with the warning)");
  sub->callback([opts] { CommandExit() = RunReport(*opts); });
}

}  // namespace replanbench::cli
