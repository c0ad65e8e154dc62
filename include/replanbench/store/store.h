// The results database of one run: <dir>/run.sqlite (SQLite, WAL) plus content-addressed PNGs
// in <dir>/images/<sha256>.png. docs/results-schema.md describes every table and column.
//
// Durability contract:
//   - BeginEpisode, CommitStep and FinishEpisode each write in ONE transaction, so a run killed
//     at any point leaves whole episodes-in-progress, whole steps and nothing else.
//   - An episode is complete only after FinishEpisode. On resume, DiscardIncompleteEpisodes()
//     deletes every row of incomplete episodes (cascading to steps, attempts, calls) and
//     unreferenced image rows; CompletedEpisodeKeys() tells the runner what to skip. A resumed
//     run then holds exactly the rows of an uninterrupted one (CanonicalDump compares them).
//   - Image files are written once (temporary file + atomic rename) before the step that
//     references them commits; a file without a row is harmless and is reused.
//
// Errors (common/error.h): a wrong run directory (a database where none is expected, none where
// one is, another schema version) is an InputError; SQLite or the file system failing while a
// run is created, opened or read (Create, Open, Runs) is a StoreError. The writes return a
// Result (kInvalid for a write the rows refuse, kIo for SQLite and the file system): the caller
// decides; the episode runner ends the episode with it as InfraError.
//
// Thread safety: a Store may be shared by the episode threads of one process; every public
// method locks an internal mutex. One process per run directory.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/common/provenance.h"
#include "replanbench/store/records.h"
#include "replanbench/store/sqlite.h"

namespace replanbench::store {

// PRAGMA user_version of the schema this build writes and reads.
inline constexpr int kSchemaVersion = 1;
// File name of the database inside a run directory.
inline constexpr const char* kDatabaseFile = "run.sqlite";

// The full schema (CREATE TABLE statements), for docs and tests.
const char* SchemaSql();

// The common provenance fields as a JSON object: git_revision, compiler, host, build_type,
// library_versions. The runner adds seeds, thread count, prompt hashes and loop choices.
nlohmann::json ProvenanceJson(const Provenance& p);

class Store {
 public:
  // Creates a new run in `dir` (made if absent). An existing run.sqlite there is an
  // InputError (use Open to resume).
  static Store Create(const std::filesystem::path& dir, const RunRecord& run);
  // Opens an existing run for resuming (read-write) or reading. `dir` may also name the
  // run.sqlite file itself. A missing database or another schema version is an InputError.
  static Store Open(const std::filesystem::path& dir);
  static Store OpenReadOnly(const std::filesystem::path& dir);

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  // The runs rows (one, or one per shard after a merge), ordered by shard then id.
  std::vector<RunRecord> Runs() const;
  const std::filesystem::path& dir() const;

  // Inserts the episode (status "running") and its configuration if new, in one transaction.
  // An episode key that exists already is a kInvalid error.
  Result<void> BeginEpisode(const EpisodeRecord& episode);
  // Writes the step with its attempts, model calls and image rows in one transaction. The
  // episode must be running and the step new (kInvalid otherwise).
  Result<void> CommitStep(const StepRecord& step);
  // Marks the episode complete with its final outcome, in one transaction. `error` names the
  // infrastructure failure for kInfraError.
  Result<void> FinishEpisode(const std::string& episode_key, Outcome outcome,
                             const std::string& finished_utc, double wall_s,
                             const std::string& error = "");

  // Keys of the episodes marked complete.
  Result<std::set<std::string>> CompletedEpisodeKeys() const;
  // Deletes every row of the episodes not marked complete; returns how many were discarded.
  Result<int> DiscardIncompleteEpisodes();

  // Encodes the image as PNG and writes <dir>/images/<sha256>.png once (atomic rename). The
  // row in `images` is written by the CommitStep that references it.
  Result<ImageRef> PutImage(const Image& image, const std::string& kind);
  std::filesystem::path ImagePath(const std::string& sha256) const;

  // Read access for the report and exports. Do not write through it.
  Database& db();

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Every row of every table as text, ordered by primary key; with `ignore_volatile`, the
// columns that legitimately differ between equal runs are left out (times, measured wall
// times and measured latencies, http attempts). Two runs with equal dumps hold equal results.
Result<std::string> CanonicalDump(Database& db, bool ignore_volatile);

// Export formats of ExportTables.
enum class ExportFormat { kCsv, kJsonl };
// Writes one file per table into `out_dir` (<table>.csv with a header row, RFC 4180 quoting;
// or <table>.jsonl, one JSON object per row, NULL as null). Returns the files written.
Result<std::vector<std::filesystem::path>> ExportTables(Database& db,
                                                        const std::filesystem::path& out_dir,
                                                        ExportFormat format);

// Merges shard runs into a new run directory `output`: every input must have the same schema
// version, grid_hash and git_revision (InputError naming the mismatch otherwise); rows are
// copied under their text keys (a key present in two inputs is an InputError) and image files
// are copied. Returns the number of episodes in the merged run.
Result<int> MergeRuns(const std::vector<std::filesystem::path>& inputs,
                      const std::filesystem::path& output);

}  // namespace replanbench::store
