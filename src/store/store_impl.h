// The Store's private parts, shared by its source files (store.cc: creating, opening, the write
// path, images; store_resume.cc: the queries and edits of a resume): the open database, the
// writer lock, the prepared write statements and the mutex every public method takes.
#pragma once

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "replanbench/store/sqlite.h"
#include "replanbench/store/store.h"

namespace replanbench::store {

// Unwraps a Result<T> inside a function returning Result<U>.
#define RB_TRY(expr)                                                    \
  do {                                                                  \
    auto rb_try_result_ = (expr);                                       \
    if (!rb_try_result_) return tl::unexpected(rb_try_result_.error()); \
  } while (0)

// Unwraps a Result<T> into a new variable `var`, or returns its error.
#define RB_TRY_ASSIGN(var, expr)                                    \
  auto var##_result_ = (expr);                                      \
  if (!var##_result_) return tl::unexpected(var##_result_.error()); \
  auto var = std::move(*var##_result_)

// Steps `st` to its end, calling `on_row()` at each row (read the columns from `st`); SQLite's
// error when a step fails.
template <class F>
Result<void> ForEachRow(Statement& st, F&& on_row) {
  while (true) {
    Result<bool> row = st.Step();
    if (!row) return tl::unexpected(row.error());
    if (!*row) return {};
    on_row();
  }
}

// BEGIN IMMEDIATE ... COMMIT, rolled back unless Commit() ran.
class Transaction {
 public:
  explicit Transaction(Database& db) : db_(db) {}
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction() {
    if (open_) (void)db_.Exec("ROLLBACK;");
  }
  Result<void> Begin() {
    RB_TRY(db_.Exec("BEGIN IMMEDIATE;"));
    open_ = true;
    return {};
  }
  Result<void> Commit() {
    RB_TRY(db_.Exec("COMMIT;"));
    open_ = false;
    return {};
  }

 private:
  Database& db_;
  bool open_ = false;
};

struct Store::Impl {
  std::optional<WriterLock> lock;  // declared first: released after the database closes
  Database db;
  std::filesystem::path dir;
  bool writable = false;
  std::mutex mutex;
  // PutImage(shared_ptr): the references of the last pictures put, by address while the
  // picture lives (an expired entry is stale: its address may be another picture's now)
  std::mutex images_mutex;
  std::map<const Image*, std::pair<std::weak_ptr<const Image>, ImageRef>> put_images;
  std::deque<const Image*> put_order;
  // the image writer: PNG encoding and the file, off the caller's thread (PutImage(shared_ptr));
  // Flush waits for it, the destructor drains it
  struct ImageWriter {
    std::mutex mutex;
    std::condition_variable wake, drained;
    std::deque<std::pair<std::filesystem::path, std::shared_ptr<const Image>>> queue;
    std::set<std::string> pending;  // file names queued or being written
    int writing = 0;
    bool stop = false;
    std::string error;  // the first failed write
    std::thread thread;
    // queues `image` for `target` unless it is queued or on disk; the first failed write's error
    Result<void> Enqueue(const std::filesystem::path& target, std::shared_ptr<const Image> image);
    Result<void> Flush();
    void Run();  // the thread
    ~ImageWriter();
  } writer;
  // prepared once for the write path
  Statement insert_config, insert_episode, insert_step, insert_attempt, insert_call, insert_image,
      insert_input, finish_episode, episode_status, step_exists;

  Result<void> PrepareWrites() {
    auto prep = [&](Statement* st, const char* sql) -> Result<void> {
      auto s = db.Prepare(sql);
      if (!s) return tl::unexpected(s.error());
      *st = std::move(*s);
      return {};
    };
    RB_TRY(prep(&insert_config,
                "INSERT OR IGNORE INTO configs (config_key, vlm_config, corrections, "
                "scenario_set, seed, variant, synthetic, options_json) "
                "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"));
    RB_TRY(prep(&insert_episode,
                "INSERT INTO episodes (episode_key, run_id, config_key, scenario_id, "
                "scenario_file, trial, task, arm, num_steps, seed, status, outcome, error, "
                "started_utc, finished_utc, wall_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, "
                "?10, 'running', NULL, '', ?11, NULL, NULL)"));
    RB_TRY(prep(&insert_step,
                "INSERT INTO steps (episode_key, step_index, instruction, category, "
                "expectation_json, outcome, n_attempts, internal_rejections, "
                "external_rejections, final_selection_json, judge_task_success, "
                "judge_selection_valid, funnel_sampled, funnel_collision_free, "
                "funnel_reachable, funnel_plannable, context_json, error, started_utc, "
                "finished_utc, wall_s, valid_candidates) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, "
                "?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22)"));
    RB_TRY(prep(&insert_attempt,
                "INSERT INTO attempts (episode_key, step_index, attempt_index, selection_json, "
                "selection_reason, format_valid, internal_verdict, internal_reason, executed, "
                "execution_ok, external_verdict, external_reason, judge_task_success, "
                "judge_selection_valid, judge_detail_json, truth_selection_consistent, "
                "truth_execution_succeeded, before_image, after_image, initial_image, error, "
                "physics_warnings_json, failure_kind) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, "
                "?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23)"));
    RB_TRY(prep(&insert_call,
                "INSERT INTO model_calls (episode_key, step_index, attempt_index, call_index, "
                "role, backend, model_id, request_hash, prompt_template_hash, latency_s, "
                "latency_modelled, prompt_tokens, completion_tokens, reasoning_tokens, "
                "raw_answer, parsed_json, outcome_class, error, http_attempts, evidence_json) "
                "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, "
                "?17, ?18, ?19, ?20)"));
    RB_TRY(prep(&insert_image,
                "INSERT OR IGNORE INTO images (sha256, width, height, kind) "
                "VALUES (?1, ?2, ?3, ?4)"));
    RB_TRY(prep(&insert_input,
                "INSERT INTO episode_inputs (episode_key, input, sha256) VALUES (?1, ?2, ?3)"));
    // an infrastructure failure is not a result: the episode stays incomplete ("failed")
    RB_TRY(prep(&finish_episode,
                "UPDATE episodes SET status = CASE WHEN ?2 = 'InfraError' THEN 'failed' ELSE "
                "'complete' END, outcome = ?2, finished_utc = ?3, wall_s = ?4, error = ?5 "
                "WHERE episode_key = ?1 AND status = 'running'"));
    RB_TRY(prep(&episode_status, "SELECT status FROM episodes WHERE episode_key = ?1"));
    return {};
  }

  // The status of an episode ("running", "complete", "failed"; "" when it is not stored).
  Result<std::string> EpisodeStatus(const std::string& episode_key) {
    episode_status.Bind(1, episode_key);
    auto row = episode_status.Step();
    const std::string status = row && *row ? episode_status.Text(0) : "";
    episode_status.Reset();
    if (!row) return tl::unexpected(row.error());
    return status;
  }

  Result<void> InsertImage(const std::optional<ImageRef>& ref) {
    if (!ref) return {};
    insert_image.Bind(1, ref->sha256).Bind(2, ref->width).Bind(3, ref->height).Bind(4, ref->kind);
    return insert_image.Run();
  }
};

}  // namespace replanbench::store
