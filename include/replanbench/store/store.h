// The results database of one run: <dir>/run.sqlite (SQLite, WAL) plus content-addressed PNGs
// in <dir>/images/<sha256>.png; docs/results-schema.md describes every column and
// docs/ARCHITECTURE.md (store) the durability and resume contract. BeginEpisode, CommitStep and
// FinishEpisode each write one transaction. One writer per run directory (an flock on
// <dir>/run.lock). Open and OpenReadOnly run SQLite's quick check.
// Errors: a wrong run directory is an InputError; SQLite or the file system failing while a run
// is created, opened or read, or a damaged database, is a StoreError; the writes return a Result
// (kInvalid: refused by the rows, kIo: SQLite or the file system).
// Thread safety: a Store may be shared by the episode threads of one process (internal mutex).
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/common/provenance.h"
#include "replanbench/store/records.h"
#include "replanbench/store/sqlite.h"

namespace replanbench::store {

// The content address under which the store keeps a picture (images.sha256): SHA-256 of its
// size, channels and pixels.
std::string ImageSha(const Image& image);

// PRAGMA user_version of the schema this build writes and reads.
// 2: attempts.physics_warnings_json, steps.valid_candidates, episode_inputs, episodes.status
// 'failed'; 3: attempts.failure_kind
inline constexpr int kSchemaVersion = 3;
// File name of the database inside a run directory.
inline constexpr const char* kDatabaseFile = "run.sqlite";

// File name of the writer's lock inside a run directory.
inline constexpr const char* kLockFile = "run.lock";

// The exclusive advisory lock of one writer on a run directory (see above). Move-only owner of
// the lock file's descriptor; the lock is released when it is destroyed.
class WriterLock {
 public:
  // Takes the lock on <dir>/run.lock without waiting; an InputError naming the holder's pid
  // and host when another writer holds it.
  explicit WriterLock(const std::filesystem::path& dir);
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;
  WriterLock(WriterLock&& other) noexcept;
  WriterLock& operator=(WriterLock&& other) noexcept;
  ~WriterLock();

 private:
  int fd_ = -1;
  std::filesystem::path path_;
};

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
  // Read-only, without the writer's lock; works in a directory this process cannot write (a
  // finished run there is read as immutable).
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

  // One stored episode as a resume sees it.
  struct StoredEpisode {
    std::string key;
    std::string status;   // "running" (interrupted), "complete" or "failed" (InfraError)
    std::string outcome;  // OutcomeName, "" while running
    std::string error;    // the infrastructure error of a failed episode
    int steps = 0;        // committed step rows
    std::map<std::string, std::string> inputs;  // episode_inputs: input name -> SHA-256
  };
  // Every episode, ordered by key.
  Result<std::vector<StoredEpisode>> Episodes() const;
  // Deletes one episode with its steps, attempts, calls and inputs (and the image and
  // configuration rows nothing references any more). A missing key is kInvalid.
  Result<void> DiscardEpisode(const std::string& episode_key);
  // Makes an incomplete ("running" or "failed") episode running again for a step-level
  // resume: the steps from the first InfraError step on are deleted, the outcome and error
  // cleared. Returns the number of steps kept (steps 1..n). A complete or missing episode is
  // kInvalid.
  Result<int> ReopenEpisode(const std::string& episode_key);
  // Deletes the steps after the first `keep` of a running episode (a step-level resume whose
  // replay diverged at step keep + 1). A missing or finished episode is kInvalid.
  Result<void> TruncateSteps(const std::string& episode_key, int keep);
  // The committed steps of an episode with their attempts and model calls, in order, decoded
  // as ReadRun decodes them (reader.h). SQLite failing or a value that does not parse is a
  // StoreError naming the table, row and column.
  std::vector<StepRecord> ReadSteps(const std::string& episode_key) const;

  // Writes the image as <dir>/images/<sha256>.png once (PNG, atomic rename); sha256 is the
  // SHA-256 of the picture's size and pixels, so equal pictures share a file. The row in
  // `images` is written by the CommitStep that references it.
  Result<ImageRef> PutImage(const Image& image, const std::string& kind);
  // The same, with the PNG encoding and the file written by the store's writer thread (off the
  // caller's critical path; FinishEpisode and FlushImages wait for it, the destructor drains
  // it; a failed write is the next call's error). A picture that several frames share (an
  // ablation's reused capture: pictures are immutable) is hashed once while it lives (the
  // store remembers the last 256 it was given, without keeping them alive).
  Result<ImageRef> PutImage(const std::shared_ptr<const Image>& image, const std::string& kind);
  // Waits until every picture put so far is on disk; the writer's first error, if any.
  Result<void> FlushImages();
  std::filesystem::path ImagePath(const std::string& sha256) const;

  // Read access for the report and exports. Do not write through it.
  Database& db();

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Every row of every table as text, ordered by primary key; with `ignore_volatile`, what does
// not change a result is left out (times, measured wall times and latencies, http attempts, and
// the thread count and host in runs.provenance_json). Two runs with equal dumps hold equal
// results, whatever --jobs they ran with.
Result<std::string> CanonicalDump(Database& db, bool ignore_volatile);

// Export formats of ExportTables.
enum class ExportFormat { kCsv, kJsonl };
// Writes one file per table into `out_dir` (<table>.csv with a header row, RFC 4180 quoting;
// or <table>.jsonl, one JSON object per row, NULL as null), all or nothing (OutputFiles: a file
// that cannot be written is a StoreError with the errno text, and none lands). Returns the
// files written; SQLite's error as kIo.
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
