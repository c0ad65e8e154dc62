#include "replanbench/store/reader.h"

#include <tuple>
#include <unordered_map>

#include "decode.h"

namespace replanbench::store {

Pricing ReadPricing(JsonReader& pricing) {
  Pricing out;
  for (const std::string& model : pricing.Keys()) {
    JsonReader m = pricing.Object(model);
    Price price;
    price.input_usd_per_mtok = m.Number("input_usd_per_mtok");
    price.output_usd_per_mtok = m.Number("output_usd_per_mtok");
    m.Finish();
    out[model] = price;
  }
  pricing.Finish();
  return out;
}

nlohmann::json PricingJson(const Pricing& pricing) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [model, price] : pricing) {
    j[model] = {{"input_usd_per_mtok", price.input_usd_per_mtok},
                {"output_usd_per_mtok", price.output_usd_per_mtok}};
  }
  return j;
}

namespace {

using internal::Row;

// `configs` by key and the run's pricing (runs.front().config_json's "pricing", if any)
void ReadConfigs(Database& db, StoredRun* run) {
  if (!run->runs.empty()) {
    const std::string origin = db.path().string() + " (runs.config_json)";
    const nlohmann::json cfg = ParseJson(run->runs.front().config_json, origin);
    if (cfg.is_object() && cfg.contains("pricing")) {
      JsonReader pricing(cfg.at("pricing"), origin, "$.pricing");
      run->pricing = ReadPricing(pricing);
    }
  }
  Statement st = internal::Select(db, "configs", " ORDER BY config_key");
  Row row = internal::RowsOf(st, db, "configs");
  while (row.Next()) {
    StoredConfig c = internal::DecodeConfig(row);
    run->configs[c.key] = std::move(c);
  }
}

internal::ImageIndex ReadImages(Database& db) {
  internal::ImageIndex images;
  Statement st = internal::Select(db, "images", "");
  Row row = internal::RowsOf(st, db, "images");
  while (row.Next()) {
    ImageRef ref = internal::DecodeImage(row);
    images[ref.sha256] = std::move(ref);
  }
  return images;
}

using AttemptKey = std::tuple<std::string, int, int>;

// the attempts of the episodes in `episode_at`, with their model calls
std::map<AttemptKey, AttemptRecord> ReadAttempts(
    Database& db, const std::map<std::string, std::size_t>& episode_at) {
  const internal::ImageIndex images = ReadImages(db);
  std::map<AttemptKey, AttemptRecord> attempts;
  {
    Statement st = internal::Select(db, "attempts", "");
    Row row = internal::RowsOf(st, db, "attempts");
    while (row.Next()) {
      const std::string key = row.Text("episode_key");
      if (!episode_at.count(key)) continue;
      AttemptRecord a = internal::DecodeAttempt(row, images);
      attempts[{key, row.Int32("step_index"), a.attempt_index}] = std::move(a);
    }
  }
  Statement st = internal::Select(db, "model_calls",
                                  " ORDER BY episode_key, step_index, attempt_index, call_index");
  Row row = internal::RowsOf(st, db, "model_calls");
  while (row.Next()) {
    auto it = attempts.find(
        {row.Text("episode_key"), row.Int32("step_index"), row.Int32("attempt_index")});
    if (it != attempts.end()) it->second.calls.push_back(internal::DecodeCall(row));
  }
  return attempts;
}

}  // namespace

StoredRun ReadRun(Store& store, const ReadOptions& options) {
  StoredRun run;
  run.runs = store.Runs();
  Database& db = store.db();
  const std::string file = db.path().string();
  ReadConfigs(db, &run);
  {
    Statement st = internal::Select(db, "episodes", " ORDER BY episode_key");
    Row row = internal::RowsOf(st, db, "episodes");
    while (row.Next()) {
      EpisodeStatus e{row.Text("episode_key"), row.Text("config_key"), row.Text("scenario_id"),
                      row.Int32("trial"), row.Text("status") == "complete"};
      run.incomplete_episodes += e.complete ? 0 : 1;
      run.statuses.push_back(std::move(e));
    }
  }
  // episodes, then their steps, attempts and calls, each matched by key
  std::map<std::string, std::size_t> episode_at;
  {
    Statement st =
        internal::Select(db, "episodes",
                         std::string(options.complete_only ? " WHERE status = 'complete'" : "") +
                             " ORDER BY episode_key");
    Row row = internal::RowsOf(st, db, "episodes");
    while (row.Next()) {
      StoredEpisode e = internal::DecodeEpisode(row, run.configs);
      episode_at[e.key] = run.episodes.size();
      run.episodes.push_back(std::move(e));
    }
  }
  std::map<std::pair<std::string, int>, StepRecord> steps;
  {
    Statement st = internal::Select(db, "steps", "");
    Row row = internal::RowsOf(st, db, "steps");
    while (row.Next()) {
      if (!episode_at.count(row.Text("episode_key"))) continue;
      StepRecord s = internal::DecodeStep(row);
      steps[{s.episode_key, s.step_index}] = std::move(s);
    }
  }
  // nest: attempts into steps, steps into episodes, each in key order
  for (auto& [key, a] : ReadAttempts(db, episode_at)) {
    auto step = steps.find({std::get<0>(key), std::get<1>(key)});
    if (step == steps.end()) {
      throw StoreError(file + ": table attempts, row (episode_key=" + std::get<0>(key) +
                       ", step_index=" + std::to_string(std::get<1>(key)) +
                       "): expected a steps row for every attempt, found none");
    }
    step->second.attempts.push_back(std::move(a));
  }
  for (auto& [key, s] : steps) {
    run.episodes[episode_at.at(key.first)].steps.push_back(std::move(s));
  }
  return run;
}

}  // namespace replanbench::store
