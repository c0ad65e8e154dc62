// The Store's resume queries and edits (store.h): which episodes are complete, the stored
// episodes with their inputs, discarding, reopening and truncating an episode, and reading its
// steps back as records (through the tables' decoders, decode.h).
#include <nlohmann/json.hpp>

#include "decode.h"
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

std::vector<StepRecord> Store::ReadSteps(const std::string& episode_key) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Database& db = impl_->db;
  const std::string of_episode = " WHERE episode_key = ?1";
  internal::ImageIndex images;
  {
    Statement st =
        internal::Select(db, "images",
                         " WHERE sha256 IN (SELECT before_image FROM attempts" + of_episode +
                             " UNION SELECT after_image FROM attempts" + of_episode +
                             " UNION SELECT initial_image FROM attempts" + of_episode + ")");
    st.Bind(1, episode_key);
    internal::Row row = internal::RowsOf(st, db, "images");
    while (row.Next()) {
      ImageRef ref = internal::DecodeImage(row);
      images[ref.sha256] = std::move(ref);
    }
  }
  std::vector<StepRecord> steps;
  std::map<int, std::size_t> by_index;
  {
    Statement st = internal::Select(db, "steps", of_episode + " ORDER BY step_index");
    st.Bind(1, episode_key);
    internal::Row row = internal::RowsOf(st, db, "steps");
    while (row.Next()) {
      by_index[row.Int32("step_index")] = steps.size();
      steps.push_back(internal::DecodeStep(row));
    }
  }
  std::map<std::pair<int, int>, AttemptRecord*> attempts;
  {
    Statement st =
        internal::Select(db, "attempts", of_episode + " ORDER BY step_index, attempt_index");
    st.Bind(1, episode_key);
    internal::Row row = internal::RowsOf(st, db, "attempts");
    while (row.Next()) {
      auto it = by_index.find(row.Int32("step_index"));
      if (it == by_index.end()) row.Fail("step_index", "a steps row", "none");
      StepRecord& step = steps[it->second];
      step.attempts.push_back(internal::DecodeAttempt(row, images));
    }
  }
  for (StepRecord& step : steps) {
    for (AttemptRecord& a : step.attempts) attempts[{step.step_index, a.attempt_index}] = &a;
  }
  Statement st = internal::Select(db, "model_calls",
                                  of_episode + " ORDER BY step_index, attempt_index, call_index");
  st.Bind(1, episode_key);
  internal::Row row = internal::RowsOf(st, db, "model_calls");
  while (row.Next()) {
    auto it = attempts.find({row.Int32("step_index"), row.Int32("attempt_index")});
    if (it == attempts.end()) row.Fail("attempt_index", "an attempts row", "none");
    it->second->calls.push_back(internal::DecodeCall(row));
  }
  return steps;
}

}  // namespace replanbench::store
