// The paper's three models over vlm::Client as Algorithm 1's Selector, InternalChecker and
// ExternalChecker: each call renders its prompt from prompts/ and the environment's PromptFacts,
// fills the synthetic models' Oracle from GroundTruth and OracleFacts (real backends never see
// it), derives the sampling seed from (episode seed, step, attempt, role) and logs a
// store::ModelCallRecord. `--vlm oracle` comes through the same adapters (docs: loop).
//
// Threads: a factory owns one client shared by its episodes: one factory per thread. Errors: a
// world without the PromptFacts (or, for a synthetic model, the OracleFacts) it needs is an
// InputError naming the scenario; a failed call is a Result, never an exception.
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
