// The Store's resume queries and edits (store.h): which episodes are complete, the stored
// episodes with their inputs, discarding, reopening and truncating an episode, and reading its
// steps back as records.
#include <nlohmann/json.hpp>

#include "replanbench/common/check.h"
#include "replanbench/store/store.h"
#include "store_impl.h"

namespace replanbench::store {

Result<std::set<std::string>> Store::CompletedEpisodeKeys() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto st = impl_->db.Prepare("SELECT episode_key FROM episodes WHERE status = 'complete'");
  if (!st) return tl::unexpected(st.error());
  std::set<std::string> keys;
  RB_TRY(ForEachRow(*st, [&] { keys.insert(st->Text(0)); }));
  return keys;
}

namespace {

// image and configuration rows that no attempt / episode references any more
Result<void> DeleteOrphans(Database& db) {
  RB_TRY(
      db.Exec("DELETE FROM images WHERE sha256 NOT IN ("
              "SELECT before_image FROM attempts WHERE before_image IS NOT NULL UNION "
              "SELECT after_image FROM attempts WHERE after_image IS NOT NULL UNION "
              "SELECT initial_image FROM attempts WHERE initial_image IS NOT NULL);"));
  return db.Exec("DELETE FROM configs WHERE config_key NOT IN (SELECT config_key FROM episodes);");
}

std::vector<std::string> StringArray(const std::string& json_text) {
  const nlohmann::json j = nlohmann::json::parse(json_text, nullptr, false);
  std::vector<std::string> out;
  if (!j.is_array()) return out;
  for (const auto& v : j) {
    if (v.is_string()) out.push_back(v.get<std::string>());
  }
  return out;
}

std::optional<bool> OptBoolOf(const Statement& st, int col) { return st.OptBool(col); }

std::optional<int> OptIntOf(const Statement& st, int col) {
  if (st.IsNull(col)) return std::nullopt;
  return static_cast<int>(st.Int(col));
}

}  // namespace

Result<int> Store::DiscardIncompleteEpisodes() {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  Transaction tx(db);
  RB_TRY(tx.Begin());
  // the foreign keys cascade from episodes to steps, attempts and model calls
  RB_TRY(db.Exec("DELETE FROM episodes WHERE status <> 'complete';"));
  const int discarded = static_cast<int>(db.Changes());
  RB_TRY(DeleteOrphans(db));
  RB_TRY(tx.Commit());
  return discarded;
}

Result<std::vector<Store::StoredEpisode>> Store::Episodes() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  auto st = db.Prepare(
      "SELECT e.episode_key, e.status, coalesce(e.outcome, ''), e.error, (SELECT count(*) FROM "
      "steps s WHERE s.episode_key = e.episode_key) FROM episodes e ORDER BY e.episode_key");
  if (!st) return tl::unexpected(st.error());
  std::vector<StoredEpisode> out;
  std::map<std::string, std::size_t> index;
  RB_TRY(ForEachRow(*st, [&] {
    StoredEpisode e;
    e.key = st->Text(0);
    e.status = st->Text(1);
    e.outcome = st->Text(2);
    e.error = st->Text(3);
    e.steps = static_cast<int>(st->Int(4));
    index[e.key] = out.size();
    out.push_back(std::move(e));
  }));
  auto in = db.Prepare("SELECT episode_key, input, sha256 FROM episode_inputs");
  if (!in) return tl::unexpected(in.error());
  RB_TRY(ForEachRow(*in, [&] {
    auto it = index.find(in->Text(0));
    if (it != index.end()) out[it->second].inputs[in->Text(1)] = in->Text(2);
  }));
  return out;
}

Result<void> Store::DiscardEpisode(const std::string& episode_key) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  Transaction tx(db);
  RB_TRY(tx.Begin());
  auto st = db.Prepare("DELETE FROM episodes WHERE episode_key = ?1");
  if (!st) return tl::unexpected(st.error());
  st->Bind(1, episode_key);
  RB_TRY(st->Run());
  if (db.Changes() != 1) {
    return MakeError(ErrorCode::kInvalid, "episode " + episode_key + ": not in the database");
  }
  RB_TRY(DeleteOrphans(db));
  RB_TRY(tx.Commit());
  return {};
}

Result<int> Store::ReopenEpisode(const std::string& episode_key) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  Transaction tx(db);
  RB_TRY(tx.Begin());
  RB_TRY_ASSIGN(status, impl_->EpisodeStatus(episode_key));
  if (status != "running" && status != "failed") {
    return MakeError(ErrorCode::kInvalid,
                     "episode " + episode_key +
                         ": expected an incomplete episode to reopen, found " +
                         (status.empty() ? std::string("none") : "status " + status));
  }
  // the steps before the first infrastructure failure (or gap) are kept
  auto first_bad = db.Prepare(
      "SELECT coalesce(min(step_index), 1 << 30) FROM steps WHERE episode_key = ?1 AND "
      "(outcome = 'InfraError' OR step_index <> (SELECT count(*) FROM steps t WHERE "
      "t.episode_key = ?1 AND t.step_index <= steps.step_index))");
  if (!first_bad) return tl::unexpected(first_bad.error());
  first_bad->Bind(1, episode_key);
  auto bad = first_bad->Step();
  if (!bad) return tl::unexpected(bad.error());
  const std::int64_t cut = first_bad->Int(0);
  auto del = db.Prepare("DELETE FROM steps WHERE episode_key = ?1 AND step_index >= ?2");
  if (!del) return tl::unexpected(del.error());
  del->Bind(1, episode_key).Bind(2, cut);
  RB_TRY(del->Run());
  auto reopen = db.Prepare(
      "UPDATE episodes SET status = 'running', outcome = NULL, error = '', finished_utc = NULL, "
      "wall_s = NULL WHERE episode_key = ?1");
  if (!reopen) return tl::unexpected(reopen.error());
  reopen->Bind(1, episode_key);
  RB_TRY(reopen->Run());
  RB_TRY(DeleteOrphans(db));
  auto kept = db.Prepare("SELECT count(*) FROM steps WHERE episode_key = ?1");
  if (!kept) return tl::unexpected(kept.error());
  kept->Bind(1, episode_key);
  auto k = kept->Step();
  if (!k) return tl::unexpected(k.error());
  const int n = static_cast<int>(kept->Int(0));
  kept->Reset();
  RB_TRY(tx.Commit());
  return n;
}

Result<void> Store::TruncateSteps(const std::string& episode_key, int keep) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  Transaction tx(db);
  RB_TRY(tx.Begin());
  RB_TRY_ASSIGN(status, impl_->EpisodeStatus(episode_key));
  if (status != "running") {
    return MakeError(ErrorCode::kInvalid, "episode " + episode_key +
                                              ": expected a running episode to truncate, found " +
                                              (status.empty() ? std::string("none") : status));
  }
  auto del = db.Prepare("DELETE FROM steps WHERE episode_key = ?1 AND step_index > ?2");
  if (!del) return tl::unexpected(del.error());
  del->Bind(1, episode_key).Bind(2, keep);
  RB_TRY(del->Run());
  RB_TRY(DeleteOrphans(db));
  RB_TRY(tx.Commit());
  return {};
}

Result<std::vector<StepRecord>> Store::ReadSteps(const std::string& episode_key) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  auto st = db.Prepare(
      "SELECT step_index, instruction, category, expectation_json, outcome, "
      "internal_rejections, external_rejections, final_selection_json, judge_task_success, "
      "judge_selection_valid, funnel_sampled, funnel_collision_free, funnel_reachable, "
      "funnel_plannable, context_json, error, started_utc, finished_utc, wall_s FROM steps "
      "WHERE episode_key = ?1 ORDER BY step_index");
  if (!st) return tl::unexpected(st.error());
  st->Bind(1, episode_key);
  std::vector<StepRecord> steps;
  std::map<int, std::size_t> by_index;
  RB_TRY(ForEachRow(*st, [&] {
    StepRecord r;
    r.episode_key = episode_key;
    r.step_index = static_cast<int>(st->Int(0));
    r.instruction = st->Text(1);
    r.category = st->Text(2);
    r.expectation_json = st->Text(3);
    ParseOutcome(st->Text(4), &r.outcome);
    r.internal_rejections = static_cast<int>(st->Int(5));
    r.external_rejections = static_cast<int>(st->Int(6));
    r.final_selection = StringArray(st->Text(7));
    r.judge_task_success = OptBoolOf(*st, 8);
    r.judge_selection_valid = OptBoolOf(*st, 9);
    r.funnel =
        FunnelCounts{OptIntOf(*st, 10), OptIntOf(*st, 11), OptIntOf(*st, 12), OptIntOf(*st, 13)};
    r.context_json = st->Text(14);
    r.error = st->Text(15);
    r.started_utc = st->Text(16);
    r.finished_utc = st->Text(17);
    r.wall_s = st->Real(18);
    by_index[r.step_index] = steps.size();
    steps.push_back(std::move(r));
  }));
  auto at = db.Prepare(
      "SELECT step_index, attempt_index, selection_json, selection_reason, format_valid, "
      "internal_verdict, internal_reason, executed, execution_ok, external_verdict, "
      "external_reason, judge_task_success, judge_selection_valid, judge_detail_json, "
      "truth_selection_consistent, truth_execution_succeeded, error FROM attempts WHERE "
      "episode_key = ?1 ORDER BY step_index, attempt_index");
  if (!at) return tl::unexpected(at.error());
  at->Bind(1, episode_key);
  RB_TRY(ForEachRow(*at, [&] {
    AttemptRecord a;
    a.attempt_index = static_cast<int>(at->Int(1));
    a.selection = StringArray(at->Text(2));
    a.selection_reason = at->Text(3);
    a.format_valid = at->Int(4) != 0;
    ParseInternalVerdict(at->Text(5), &a.internal_verdict);
    a.internal_reason = at->Text(6);
    a.executed = at->Int(7) != 0;
    a.execution_ok = OptBoolOf(*at, 8);
    ParseExternalVerdict(at->Text(9), &a.external_verdict);
    a.external_reason = at->Text(10);
    a.judge_task_success = OptBoolOf(*at, 11);
    a.judge_selection_valid = OptBoolOf(*at, 12);
    a.judge_detail_json = at->Text(13);
    a.truth_selection_consistent = OptBoolOf(*at, 14);
    a.truth_execution_succeeded = OptBoolOf(*at, 15);
    a.error = at->Text(16);
    auto it = by_index.find(static_cast<int>(at->Int(0)));
    if (it != by_index.end()) steps[it->second].attempts.push_back(std::move(a));
  }));
  auto calls = db.Prepare(
      "SELECT step_index, attempt_index, call_index, role, backend, model_id, request_hash, "
      "prompt_template_hash, latency_s, latency_modelled, prompt_tokens, completion_tokens, "
      "reasoning_tokens, raw_answer, parsed_json, outcome_class, error, http_attempts FROM "
      "model_calls WHERE episode_key = ?1 ORDER BY step_index, attempt_index, call_index");
  if (!calls) return tl::unexpected(calls.error());
  calls->Bind(1, episode_key);
  RB_TRY(ForEachRow(*calls, [&] {
    ModelCallRecord c;
    c.call_index = static_cast<int>(calls->Int(2));
    c.role = calls->Text(3);
    c.backend = calls->Text(4);
    c.model_id = calls->Text(5);
    c.request_hash = calls->Text(6);
    c.prompt_template_hash = calls->Text(7);
    c.latency_s = calls->Real(8);
    c.latency_modelled = calls->Int(9) != 0;
    c.prompt_tokens = calls->OptInt(10);
    c.completion_tokens = calls->OptInt(11);
    c.reasoning_tokens = calls->OptInt(12);
    c.raw_answer = calls->Text(13);
    c.parsed_json = calls->Text(14);
    c.outcome_class = calls->Text(15);
    c.error = calls->Text(16);
    c.http_attempts = static_cast<int>(calls->Int(17));
    auto it = by_index.find(static_cast<int>(calls->Int(0)));
    if (it == by_index.end()) return;
    for (AttemptRecord& a : steps[it->second].attempts) {
      if (a.attempt_index == calls->Int(1)) a.calls.push_back(std::move(c));
    }
  }));
  return steps;
}

}  // namespace replanbench::store
