// The paper's three models over vlm::Client: the Action Target Selection Model, the Internal
// Correction Model's consistency check and the External Correction Model, as the Selector /
// InternalChecker / ExternalChecker of Algorithm 1.
//
// Each call renders its prompt from prompts/ (vlm::PromptSet) and the environment's PromptFacts,
// fills the synthetic models' Oracle from its GroundTruth and OracleFacts (ground truth; real
// backends never see it), derives the sampling seed from (episode seed, step, attempt, role),
// and logs a store::ModelCallRecord.
// Inputs follow Algorithm 1's signatures: selection gets (x_t, l_current, O), the internal check
// (x_t, o_target, l, O) — no history —, the external check (x_t, x_new, l), plus the history
// only with LoopOptions::external_sees_history and the step's initial image with
// BeforeImage::kKeepInitial (as an extra "<figure_0>" part before the template's images).
//
// `--vlm oracle` (vlm/perfect_model.h) comes through the same adapters: its selector reads only
// the rendered prompt (the Oracle attached to selection requests is for synthetic models and is
// ignored), its checkers are ground-truth verifiers answering from the Oracle filled here.
//
// A factory owns one client shared by the episodes it makes: use one factory per thread.
//
// Errors: a world without the PromptFacts (or, for a synthetic model, the OracleFacts) it needs
// is an InputError naming the scenario; a failed call is a Result for Algorithm 1 (the step's
// InfraError), never an exception.
#pragma once

#include <memory>
#include <string>

#include "replanbench/loop/episode_runner.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/prompts.h"

namespace replanbench::loop {

class VlmModelFactory : public ModelFactory {
 public:
  // `name` is the --vlm argument as given ("synthetic:o4-mini", "oracle").
  VlmModelFactory(std::string name, std::unique_ptr<vlm::Client> client, vlm::PromptSet prompts);

  // Throws InputError when the context lacks PromptFacts, or OracleFacts for synthetic models.
  EpisodeModels Make(const EpisodeModelContext& context) override;
  std::string Name() const override { return name_; }
  bool Synthetic() const override;
  std::map<std::string, std::string> PromptHashes() const override { return prompts_.hashes(); }
  nlohmann::json Describe() const override;

 private:
  std::string name_;
  std::unique_ptr<vlm::Client> client_;
  vlm::PromptSet prompts_;
};

}  // namespace replanbench::loop
