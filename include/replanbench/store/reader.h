// The typed rows of a results database (records.h), read through the one decoder per table
// (src/store/decode.h): episodes with their steps, attempts and calls nested in key order, enum
// names as enums, JSON id arrays as vectors, images joined, pricing typed. A value that does not
// parse, or SQLite failing, is a StoreError naming the file, table, row and column.
// Not thread-safe beyond what Store guarantees: call it on a Store no thread writes to.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "replanbench/common/json_strict.h"
#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::store {

// The price of a model's tokens, USD per million tokens (the grid's "pricing" entries, echoed in
// the run's config_json).
struct Price {
  double input_usd_per_mtok = 0;   // prompt tokens
  double output_usd_per_mtok = 0;  // completion tokens (reasoning included)
};
// Model id or VLM configuration name -> price.
using Pricing = std::map<std::string, Price>;

// Reads a pricing object {"<model id or VLM name>": {"input_usd_per_mtok": x,
// "output_usd_per_mtok": y}} strictly (both prices required, no other keys): the
// grid loader and ReadRun share it, so the run's echo is read as strictly as the grid was.
Pricing ReadPricing(JsonReader& pricing);
// The pricing object as JSON (the run's config_json echo).
nlohmann::json PricingJson(const Pricing& pricing);

// One row of `configs` with its key as stored.
struct StoredConfig {
  std::string key;  // config_key
  ConfigRecord record;
};

// One row of `episodes`, its configuration, and its recorded steps.
struct StoredEpisode {
  std::string key;                      // episode_key as stored
  std::string config_key;               // its configs row
  EpisodeRecord record;                 // record.config is the configs row
  bool complete = false;                // status 'complete' (FinishEpisode ran)
  Outcome outcome = Outcome::kSuccess;  // the final outcome; meaningful only when complete
  std::string error;                    // the infrastructure failure for kInfraError
  std::string finished_utc;             // "" while running
  double wall_s = 0;                    // seconds; 0 while running
  std::vector<StepRecord> steps;        // the recorded steps, ordered by step_index
};

// Where an episode row stands, whatever its status (complete, running, failed).
struct EpisodeStatus {
  std::string key;  // episode_key
  std::string config_key;
  std::string scenario_id;
  int trial = 0;
  bool complete = false;  // status 'complete'
};

// Everything ReadRun returns.
struct StoredRun {
  std::vector<RunRecord> runs;                  // Store::Runs()
  std::map<std::string, StoredConfig> configs;  // by config_key
  std::vector<StoredEpisode> episodes;          // ordered by episode_key
  int incomplete_episodes = 0;                  // episodes whose status is not 'complete'
  std::vector<EpisodeStatus> statuses;          // every episode row, ordered by key
  Pricing pricing;                              // runs.front().config_json's "pricing", if any
};

struct ReadOptions {
  // Leave out the episodes that are not complete (they are still counted in
  // incomplete_episodes). Their steps are never read.
  bool complete_only = true;
};

// Reads the run. A query failure or a value that does not parse is an InputError.
StoredRun ReadRun(Store& store, const ReadOptions& options = {});

}  // namespace replanbench::store
