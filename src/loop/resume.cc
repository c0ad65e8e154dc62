#include "replanbench/loop/resume.h"

#include <fstream>
#include <sstream>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

std::string Relative(const fs::path& file) {
  std::error_code ec;
  const fs::path rel = fs::relative(file, SourceRoot(), ec);
  if (ec || rel.empty() || rel.native().rfind("..", 0) == 0) return file.string();
  return rel.generic_string();
}

// the hash of one entry of a JSON object file ("" when the file or the entry is absent)
std::string EntrySha256(const fs::path& file, const std::string& name) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return "";
  const nlohmann::json j = ReadJsonFile(file);
  if (!j.is_object() || !j.contains(name)) return "";
  return Sha256Hex(j[name].dump());
}

// what a stored answer's selection call looks like to Algorithm 1
Selection RecordedSelection(const store::AttemptRecord& a, const store::ModelCallRecord& c) {
  Selection s;
  s.raw = c.raw_answer;
  if (c.outcome_class != "ok" && a.selection.empty()) {
    s.parsed = false;
    s.parse_error = c.outcome_class + ": " + c.error;
    return s;
  }
  s.ids = a.selection;
  s.reason = a.selection_reason;
  return s;
}

Verdict RecordedVerdict(bool yes, const std::string& rejection_reason,
                        const store::ModelCallRecord& c) {
  Verdict v;
  v.raw = c.raw_answer;
  v.yes = yes;
  const nlohmann::json parsed = c.parsed_json.empty()
                                    ? nlohmann::json()
                                    : nlohmann::json::parse(c.parsed_json, nullptr, false);
  v.parsed = parsed.is_object() && !parsed.value("verdict", "").empty();
  v.reason = yes ? (parsed.is_object() ? parsed.value("reason", "") : "") : rejection_reason;
  return v;
}

// the stored attempt and its call of `role`, or ReplayDiverged
struct Recorded {
  const std::vector<store::StepRecord>* steps = nullptr;

  bool Covers(int step) const { return steps && step < static_cast<int>(steps->size()); }

  std::pair<const store::AttemptRecord*, const store::ModelCallRecord*> Find(
      int step, int attempt, const char* role) const {
    const store::StepRecord& s = (*steps)[step];
    for (const store::AttemptRecord& a : s.attempts) {
      if (a.attempt_index != attempt + 1) continue;
      for (const store::ModelCallRecord& c : a.calls) {
        if (c.role == role) return {&a, &c};
      }
    }
    throw ReplayDiverged(s.step_index, std::string("the replay asks for a ") + role +
                                           " answer in attempt " + std::to_string(attempt + 1) +
                                           " that the database does not hold");
  }
};

class ReplaySelector : public Selector {
 public:
  ReplaySelector(Selector* live, Recorded recorded) : live_(live), recorded_(recorded) {}
  Result<Selection> Select(const SelectionRequest& q) override {
    if (!recorded_.Covers(q.step)) return live_->Select(q);
    auto [a, c] = recorded_.Find(q.step, q.attempt, "selection");
    return RecordedSelection(*a, *c);
  }

 private:
  Selector* live_;
  Recorded recorded_;
};

class ReplayInternal : public InternalChecker {
 public:
  ReplayInternal(InternalChecker* live, Recorded recorded) : live_(live), recorded_(recorded) {}
  Result<Verdict> Check(const InternalRequest& q) override {
    if (!recorded_.Covers(q.step)) return live_->Check(q);
    auto [a, c] = recorded_.Find(q.step, q.attempt, "internal");
    return RecordedVerdict(a->internal_verdict == store::InternalVerdict::kAccept,
                           a->internal_reason, *c);
  }

 private:
  InternalChecker* live_;
  Recorded recorded_;
};

class ReplayExternal : public ExternalChecker {
 public:
  ReplayExternal(ExternalChecker* live, Recorded recorded) : live_(live), recorded_(recorded) {}
  Result<Verdict> Check(const ExternalRequest& q) override {
    if (!recorded_.Covers(q.step)) return live_->Check(q);
    auto [a, c] = recorded_.Find(q.step, q.attempt, "external");
    return RecordedVerdict(a->external_verdict == store::ExternalVerdict::kYes, a->external_reason,
                           *c);
  }

 private:
  ExternalChecker* live_;
  Recorded recorded_;
};

std::string Bool(const std::optional<bool>& b) { return b ? (*b ? "1" : "0") : "null"; }

// the stored episodes that `episodes` does not name: "<key> (<scenario input>)"
std::vector<std::string> RemovedEpisodes(const std::vector<store::Store::StoredEpisode>& stored,
                                         const std::vector<store::EpisodeRecord>& episodes) {
  std::set<std::string> played;
  for (const store::EpisodeRecord& e : episodes) played.insert(e.Key());
  std::vector<std::string> out;
  for (const store::Store::StoredEpisode& s : stored) {
    if (played.count(s.key)) continue;
    std::string scenario;
    for (const auto& [name, sha] : s.inputs) {
      if (name.rfind("scenario:", 0) == 0) scenario = name;
    }
    out.push_back(s.key + (scenario.empty() ? "" : " (" + scenario + ")"));
  }
  return out;
}

}  // namespace

std::string FileSha256(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read the file to hash it");
  std::stringstream ss;
  ss << in.rdbuf();
  return Sha256Hex(ss.str());
}

InputHashes ScenarioInputs(const Scenario& scenario) {
  if (scenario.file.empty()) return {};
  // the parsed content, so a whitespace-only reformat is no change
  InputHashes in{
      {"scenario:" + Relative(scenario.file), Sha256Hex(ReadJsonFile(scenario.file).dump())}};
  // a grid's visual variant: the factors it played under
  if (!scenario.variant.empty()) {
    in["visual:" + scenario.variant] = Sha256Hex(VisualFactorsJson(scenario.perturbations).dump());
  }
  return in;
}

InputHashes VlmInputs(const std::string& vlm, const fs::path& vlm_config) {
  if (const VlmSpecName spec = SplitVlmSpec(vlm); spec.kind == VlmSpecKind::kSynthetic) {
    // a sweep point, "synthetic:o4-mini{p=v}", depends on its base profile's entry
    const std::string& profile = spec.base;
    const std::string sha = EntrySha256(DataPath("configs/synthetic_profiles.json"), profile);
    return sha.empty() ? InputHashes{} : InputHashes{{"profile:" + profile, sha}};
  }
  const fs::path file = vlm_config.empty() ? DataPath("configs/vlm.json") : vlm_config;
  const std::string sha = EntrySha256(file, vlm);
  return sha.empty() ? InputHashes{} : InputHashes{{"vlm:" + vlm, sha}};
}

InputHashes PromptInputs(const std::map<std::string, std::string>& prompt_hashes) {
  InputHashes out;
  for (const auto& [name, sha] : prompt_hashes) out["prompt:" + name] = sha;
  return out;
}

std::vector<std::string> ChangedInputs(const InputHashes& stored, const InputHashes& now) {
  std::vector<std::string> out;
  for (const auto& [name, sha] : stored) {
    auto it = now.find(name);
    if (it == now.end() || it->second != sha) out.push_back(name);
  }
  for (const auto& [name, sha] : now) {
    if (!stored.count(name)) out.push_back(name);
  }
  return out;
}

ResumePlan PlanResume(store::Store& db, const std::vector<store::EpisodeRecord>& episodes,
                      bool replay_changed, const fs::path& dir) {
  auto fail = [&](const Error& e) { throw StoreError(dir.string() + ": " + e.ToString()); };
  Result<std::vector<store::Store::StoredEpisode>> stored = db.Episodes();
  if (!stored) fail(stored.error());
  std::map<std::string, const store::Store::StoredEpisode*> by_key;
  for (const auto& e : *stored) by_key[e.key] = &e;

  // first the checks, so that a refused resume writes nothing
  const std::vector<std::string> removed = RemovedEpisodes(*stored, episodes);
  if (!removed.empty() && !replay_changed) {
    std::string list;
    for (const std::string& r : removed) list += "\n  " + r;
    throw InputError(
        dir.string() + ": --resume: the run holds " + std::to_string(removed.size()) +
        " episode(s) that this run no longer plays (scenario removed or renamed):" + list +
        "\nrestore the scenarios, pass --replay-changed to drop those episodes, or "
        "choose another --out");
  }
  std::map<std::string, int> changed_inputs;  // input -> episodes affected
  std::vector<std::pair<std::string, std::vector<std::string>>> changed;
  for (const store::EpisodeRecord& e : episodes) {
    auto it = by_key.find(e.Key());
    if (it == by_key.end()) continue;
    std::vector<std::string> names = ChangedInputs(it->second->inputs, e.inputs);
    if (names.empty()) continue;
    for (const std::string& n : names) ++changed_inputs[n];
    changed.emplace_back(e.Key(), std::move(names));
  }
  if (!changed.empty() && !replay_changed) {
    std::string list;
    for (const auto& [name, n] : changed_inputs) {
      list += "\n  " + name + " (" + std::to_string(n) + " episode" + (n == 1 ? "" : "s") + ")";
    }
    throw InputError(dir.string() + ": --resume: the inputs of " + std::to_string(changed.size()) +
                     " recorded episode(s) changed since they were played:" + list +
                     "\nrestore the files, pass --replay-changed to play only those episodes "
                     "again, or choose another --out");
  }

  ResumePlan plan;
  for (const std::string& r : removed) {
    const std::string key = r.substr(0, r.find(' '));
    if (Result<void> d = db.DiscardEpisode(key); !d) fail(d.error());
    plan.notes.push_back(key + ": dropped (no longer played)");
    ++plan.dropped;
  }
  std::set<std::string> replayed;
  for (const auto& [key, names] : changed) {
    if (Result<void> r = db.DiscardEpisode(key); !r) fail(r.error());
    std::string what;
    for (const std::string& n : names) what += (what.empty() ? "" : ", ") + n;
    plan.notes.push_back(key + ": replayed (changed: " + what + ")");
    replayed.insert(key);
    ++plan.replayed_changed;
  }
  for (const store::EpisodeRecord& e : episodes) {
    auto it = by_key.find(e.Key());
    if (it == by_key.end() || replayed.count(e.Key())) continue;
    const store::Store::StoredEpisode& s = *it->second;
    if (s.status == "complete") {
      plan.completed.insert(s.key);
      continue;
    }
    if (s.status == "failed") ++plan.retried;
    Result<int> kept = db.ReopenEpisode(s.key);
    if (!kept) fail(kept.error());
    if (*kept == 0) {
      // nothing to continue from: the episode starts afresh
      if (Result<void> r = db.DiscardEpisode(s.key); !r) fail(r.error());
      ++plan.discarded;
      continue;
    }
    plan.continued[s.key] = *kept;
  }
  return plan;
}

std::optional<std::vector<store::StepRecord>> ContinuationOf(
    store::Store& db, const std::map<std::string, int>& continued, const std::string& key) {
  if (!continued.count(key)) return std::nullopt;
  return db.ReadSteps(key);
}

ReplayedModels ReplayModels(Selector* live_selector, InternalChecker* live_internal,
                            ExternalChecker* live_external,
                            const std::vector<store::StepRecord>* recorded) {
  const Recorded r{recorded};
  ReplayedModels m;
  m.selector = std::make_unique<ReplaySelector>(live_selector, r);
  m.internal = std::make_unique<ReplayInternal>(live_internal, r);
  m.external = std::make_unique<ReplayExternal>(live_external, r);
  return m;
}

std::string StepDifference(const store::StepRecord& a, const store::StepRecord& b) {
  auto differs = [](const std::string& what, const std::string& x, const std::string& y) {
    return what + " (recorded " + x + ", replayed " + y + ")";
  };
  if (a.outcome != b.outcome) {
    return differs("outcome", store::OutcomeName(a.outcome), store::OutcomeName(b.outcome));
  }
  if (a.attempts.size() != b.attempts.size()) {
    return differs("attempts", std::to_string(a.attempts.size()),
                   std::to_string(b.attempts.size()));
  }
  if (a.final_selection != b.final_selection) {
    return differs("final selection", nlohmann::json(a.final_selection).dump(),
                   nlohmann::json(b.final_selection).dump());
  }
  if (a.judge_task_success != b.judge_task_success) {
    return differs("judge", Bool(a.judge_task_success), Bool(b.judge_task_success));
  }
  for (std::size_t i = 0; i < a.attempts.size(); ++i) {
    const store::AttemptRecord& x = a.attempts[i];
    const store::AttemptRecord& y = b.attempts[i];
    const std::string at = "attempt " + std::to_string(i + 1) + " ";
    if (x.executed != y.executed || x.execution_ok != y.execution_ok) {
      return differs(at + "execution", Bool(x.execution_ok), Bool(y.execution_ok));
    }
    if (x.judge_task_success != y.judge_task_success) {
      return differs(at + "judge", Bool(x.judge_task_success), Bool(y.judge_task_success));
    }
  }
  if (nlohmann::json::parse(a.context_json, nullptr, false) !=
      nlohmann::json::parse(b.context_json, nullptr, false)) {
    return differs("reasoning context", a.context_json, b.context_json);
  }
  return "";
}

}  // namespace replanbench::loop
