#include "replanbench/video/replay.h"

#include <charconv>
#include <cstdio>
#include <map>
#include <memory>
#include <set>

#include "replanbench/common/provenance.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/forwarding_environment.h"
#include "replanbench/loop/resume.h"
#include "replanbench/store/reader.h"
#include "replanbench/video/motion.h"

namespace replanbench::video {

namespace {

using loop::Environment;

// the loop options a configs row echoes (loop::ToJson)
loop::LoopOptions ParseLoopOptions(const std::string& text, const std::string& where) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object()) throw InputError(where + ": options_json is not a JSON object");
  loop::LoopOptions o;
  auto name = [&](const char* key, auto parse, auto* out) {
    if (!j.contains(key)) return;
    const auto value = j[key].is_string() ? parse(j[key].get<std::string>()) : std::nullopt;
    if (!value) {
      throw InputError(where + ": options_json." + key + ": unknown value " + j[key].dump());
    }
    *out = *value;
  };
  name("corrections", loop::ParseCorrections, &o.corrections);
  name("after_failure", loop::ParseAfterFailure, &o.after_failure);
  name("unexecutable", loop::ParseUnexecutable, &o.unexecutable);
  name("before_image", loop::ParseBeforeImage, &o.before_image);
  name("second_view", loop::ParseSecondView, &o.second_view);
  o.max_internal_rejections = j.value("max_internal_rejections", o.max_internal_rejections);
  o.max_external_failures = j.value("max_external_failures", o.max_external_failures);
  o.external_sees_history = j.value("external_sees_history", o.external_sees_history);
  o.external_grip_measurements =
      j.value("external_grip_measurements", o.external_grip_measurements);
  o.annotate_images = j.value("annotate_images", o.annotate_images);
  o.shuffle_candidates = j.value("shuffle_candidates", o.shuffle_candidates);
  o.occlusion_free_render = j.value("occlusion_free_render", o.occlusion_free_render);
  return o;
}

// models that never answer: every call of a replay comes from the record (loop::ReplayModels)
struct NoCall : loop::Selector, loop::InternalChecker, loop::ExternalChecker {
  [[noreturn]] static void Diverged(int step) {
    throw loop::ReplayDiverged(step, "the replay asks a model call the run did not record");
  }
  Result<loop::Selection> Select(const loop::SelectionRequest& r) override { Diverged(r.step + 1); }
  Result<loop::Verdict> Check(const loop::InternalRequest& r) override { Diverged(r.step + 1); }
  Result<loop::Verdict> Check(const loop::ExternalRequest& r) override { Diverged(r.step + 1); }
};

class NoCallModels : public loop::ModelFactory {
 public:
  NoCallModels(std::string name, bool synthetic) : name_(std::move(name)), synthetic_(synthetic) {}
  loop::EpisodeModels Make(const loop::EpisodeModelContext&) override {
    return {std::make_unique<NoCall>(), std::make_unique<NoCall>(), std::make_unique<NoCall>()};
  }
  std::string Name() const override { return name_; }
  bool Synthetic() const override { return synthetic_; }
  std::map<std::string, std::string> PromptHashes() const override { return {}; }
  nlohmann::json Describe() const override { return nlohmann::json::object(); }

 private:
  std::string name_;
  bool synthetic_;
};

// What the replay keeps: the motion of each attempt asked for, every after image.
struct Recording {
  const ReplayRequest* request = nullptr;
  MotionRecorder recorder;
  std::map<std::pair<int, int>, std::vector<MotionSample>> motions;  // (step, attempt) 1-based
  std::map<std::pair<int, int>, std::shared_ptr<const Image>> after;
  explicit Recording(double period) : recorder(period) {}
  bool Wanted(int step, int attempt) const {
    return (request->step == 0 || request->step == step) &&
           (request->attempt == 0 || request->attempt == attempt);
  }
};

// The episode's environment with the recorder around each execution asked for.
class RecordingEnvironment : public loop::ForwardingEnvironment {
 public:
  RecordingEnvironment(std::unique_ptr<Environment> inner, Recording* capture)
      : ForwardingEnvironment(std::move(inner)), capture_(capture) {}
  loop::ExecutionResult Execute(const loop::ExecuteRequest& r) override {
    const std::pair<int, int> key{r.step + 1, r.attempt + 1};
    if (r.attempt < 0 || !capture_->Wanted(key.first, key.second)) return inner().Execute(r);
    capture_->recorder.StartOnNextStep();
    loop::ExecutionResult result = inner().Execute(r);
    capture_->recorder.Stop();
    capture_->motions[key] = capture_->recorder.Take();
    return result;
  }
  // after images by their label: "step<s>.attempt<a>.after" (0-based, algorithm.cc)
  loop::Frame Capture(int index, const std::string& label) override {
    loop::Frame f = inner().Capture(index, label);
    int step = 0, attempt = 0;
    if (std::sscanf(label.c_str(), "step%d.attempt%d.after", &step, &attempt) == 2) {
      capture_->after[{step + 1, attempt + 1}] = f.image;
    }
    return f;
  }

 private:
  Recording* capture_;
};

class RecordingFactory : public loop::EnvironmentFactory {
 public:
  RecordingFactory(const loop::EnvironmentFactory& inner, Recording* capture)
      : inner_(inner), capture_(capture) {}
  std::unique_ptr<Environment> Make(const loop::Scenario& scenario, std::uint64_t seed,
                                    const loop::ImageOptions& images) const override {
    return std::make_unique<RecordingEnvironment>(inner_.Make(scenario, seed, images), capture_);
  }
  std::string Backend() const override { return inner_.Backend(); }

 private:
  const loop::EnvironmentFactory& inner_;
  Recording* capture_;
};

Result<const store::StoredEpisode*> FindEpisode(const store::StoredRun& run, const std::string& key,
                                                const std::string& dir) {
  for (const store::StoredEpisode& e : run.episodes) {
    if (e.key == key) return &e;
  }
  std::string known;
  for (std::size_t i = 0; i < run.episodes.size() && i < 5; ++i) {
    known += (i ? ", " : "") + run.episodes[i].key;
  }
  return MakeError(ErrorCode::kNotFound, dir + ": --episode: no complete episode '" + key + "' (" +
                                             std::to_string(run.episodes.size()) + " episodes" +
                                             (known.empty() ? "" : ", e.g. " + known) + ")");
}

// the run's render size and camera: the stored pictures' size
std::pair<int, int> StoredImageSize(const store::StoredEpisode& e) {
  for (const store::StepRecord& s : e.steps) {
    for (const store::AttemptRecord& a : s.attempts) {
      if (a.after_image) return {a.after_image->width, a.after_image->height};
    }
  }
  return {640, 360};
}

// the scenario as the run read it: the file must exist and hash as the episode recorded it
Result<loop::Scenario> ScenarioOf(const store::StoredEpisode& e,
                                  const std::map<std::string, std::string>& inputs,
                                  const std::string& dir) {
  const std::filesystem::path file = DataPath(e.record.scenario_file);
  if (!std::filesystem::exists(file)) {
    return MakeError(ErrorCode::kNotFound,
                     dir + ": episode " + e.key + ": its scenario file " + file.string() +
                         " does not exist (REPLANBENCH_ROOT names the data root)");
  }
  loop::Scenario scenario = loop::LoadScenario(file);
  const std::vector<std::string> changed = loop::ChangedInputs(
      [&] {
        loop::InputHashes stored;
        for (const auto& [name, hash] : inputs) {
          if (name.rfind("scenario:", 0) == 0) stored[name] = hash;
        }
        return stored;
      }(),
      loop::ScenarioInputs(scenario));
  if (!changed.empty()) {
    return MakeError(ErrorCode::kInvalid,
                     dir + ": episode " + e.key + ": " + changed.front() +
                         " changed since the run: the replay would not be the run's");
  }
  return scenario;
}

// every replayed after image must be the stored picture
Result<void> CheckAfterImages(store::Store& db, const store::StoredEpisode& e,
                              const Recording& capture) {
  for (const store::StepRecord& s : e.steps) {
    for (const store::AttemptRecord& a : s.attempts) {
      if (!a.after_image) continue;
      const auto it = capture.after.find({s.step_index, a.attempt_index});
      const std::string where = db.dir().string() + ": episode " + e.key + " step " +
                                std::to_string(s.step_index) + " attempt " +
                                std::to_string(a.attempt_index);
      if (it == capture.after.end() || !it->second) {
        return MakeError(ErrorCode::kInvalid, where + ": the replay captured no after image");
      }
      Result<Image> stored = ReadPng(db.ImagePath(a.after_image->sha256));
      if (!stored) return MakeError(stored.error().code, where + ": " + stored.error().ToString());
      if (stored->pixels != it->second->pixels || stored->width != it->second->width) {
        return MakeError(ErrorCode::kInvalid,
                         where +
                             ": the replay diverged (its after image differs from the stored "
                             "one): the simulator did not end in the stored state");
      }
    }
  }
  return {};
}

}  // namespace

Result<std::vector<AttemptMotion>> ReplayEpisode(store::Store& db, const ReplayRequest& request) {
  return ReplayEpisode(db, store::ReadRun(db), request);
}

Result<std::vector<AttemptMotion>> ReplayEpisode(store::Store& db, const store::StoredRun& run,
                                                 const ReplayRequest& request) {
  const std::string dir = db.dir().string();
  if (!(request.fps > 0 && request.fps <= 60)) {
    throw InputError("video: frames per second must be within (0, 60]");
  }
  const Result<const store::StoredEpisode*> found = FindEpisode(run, request.episode, dir);
  if (!found) return tl::unexpected(found.error());
  const store::StoredEpisode& e = **found;
  const store::ConfigRecord& c = e.record.config;
  // the run's configuration, as the episode runner made it
  loop::RunConfig config;
  config.loop = ParseLoopOptions(c.options_json, dir + ": configs " + e.config_key);
  config.scenario_set = c.scenario_set;
  config.seed = c.seed;
  config.variant = c.variant;
  config.trial = e.record.trial;
  // the episode's inputs (episode_inputs) as a resume reads them
  std::map<std::string, std::string> inputs;
  Result<std::vector<store::Store::StoredEpisode>> listed = db.Episodes();
  if (!listed) throw StoreError(dir + ": " + listed.error().ToString());
  for (const store::Store::StoredEpisode& l : *listed) {
    if (l.key == e.key) inputs = l.inputs;
  }
  const auto physics = inputs.find("physics");
  if (inputs.find("model:models/cell.xml") == inputs.end()) {
    return MakeError(ErrorCode::kInvalid,
                     dir + ": episode " + e.key +
                         " did not run in the simulated cell (--env mujoco): it has no motion");
  }
  const Result<loop::Scenario> scenario = ScenarioOf(e, inputs, dir);
  if (!scenario) return tl::unexpected(scenario.error());
  if (scenario->adversarial) {
    // the runner finishes a recorded isolated check as recorded: nothing would be played
    return MakeError(ErrorCode::kInvalid,
                     dir + ": episode " + e.key +
                         " is an isolated adversarial check (a forged input): it is not replayed");
  }
  env::MujocoEnvironmentOptions mo;
  std::tie(mo.width, mo.height) = StoredImageSize(e);
  if (physics != inputs.end())
    mo.physics = env::ParsePhysicsOrThrow(physics->second, dir + ": physics");
  // a run with a thinned funnel (run --funnel-samples) stores its sample count
  if (const auto samples = inputs.find("funnel_samples"); samples != inputs.end()) {
    const std::string& text = samples->second;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), mo.num_samples);
    if (ec != std::errc() || end != text.data() + text.size() || mo.num_samples < 1) {
      throw InputError(dir + ": funnel_samples: expected a positive integer, found \"" + text +
                       "\"");
    }
  }
  // no memo around the cell: every execution is played (and recorded)
  const std::shared_ptr<const sim::World> world = sim::World::LoadCell();
  const env::MujocoEnvironmentFactory cell(world, mo);
  Recording capture(1.0 / request.fps);
  capture.request = &request;
  const RecordingFactory recording(cell, &capture);
  NoCallModels models(c.vlm_config, c.synthetic);
  loop::EpisodeRunner runner(config, recording, models, nullptr);
  const std::string episode = dir + ": episode " + e.key + ": ";
  if (runner.EpisodeSeed(*scenario) != e.record.seed) {
    return MakeError(ErrorCode::kInvalid, episode + "its seed " + std::to_string(e.record.seed) +
                                              " is not the one the run's seeds give");
  }
  const Result<loop::EpisodeResult> result = [&] {
    sim::ScopedStepObserver observe(&capture.recorder);
    return runner.Replay(*scenario, e.steps);
  }();
  if (!result) {
    return MakeError(ErrorCode::kInvalid,
                     episode + "the replay diverged at " + result.error().message);
  }
  if (!result->error.empty()) {
    return MakeError(ErrorCode::kInvalid, episode + "the replay failed: " + result->error);
  }
  if (Result<void> same = CheckAfterImages(db, e, capture); !same) {
    return tl::unexpected(same.error());
  }
  // the frames of the attempts asked for
  std::vector<AttemptMotion> out;
  for (auto& [key, samples] : capture.motions) {
    if (samples.size() < 2) continue;  // nothing stepped
    out.push_back(AttemptMotion{
        key.first, key.second,
        RenderMotion(*world, samples, request.camera, request.width, request.height)});
  }
  return out;
}

}  // namespace replanbench::video
