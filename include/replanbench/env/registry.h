// The environments by name: one table maps each name (mujoco, kinematic) to its kind and a
// factory made from typed options. Names and physics modes are parsed here, at the edge; every
// command and the ablation driver build their environments through MakeEnvironmentFactory.
//
// Threads: pure functions; the factories it makes are thread-safe (environment.h). Errors: an
// unknown name or physics mode is an InputError naming `where` (a flag or a JSON path), the
// names allowed and the value found; loading the cell's model may throw InputError/SimError.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/loop/environment.h"
#include "replanbench/skills/executor.h"

namespace replanbench::env {

enum class EnvKind {
  kMujoco,     // the simulated cell (MujocoEnvironmentFactory)
  kKinematic,  // the physics-free stand-in (KinematicEnvironmentFactory)
};

const char* EnvKindName(EnvKind kind);
std::optional<EnvKind> ParseEnvKind(std::string_view name);
EnvKind ParseEnvKindOrThrow(std::string_view name, std::string_view where);
// Every name, in table order (for a strict JSON reader's allowed list and help texts).
std::vector<std::string> EnvKindNames();

// The skills' physics mode by name ("hybrid", "full"), or an InputError naming `where`.
skills::PhysicsMode ParsePhysicsOrThrow(std::string_view name, std::string_view where);

inline constexpr int kPaperFunnelSamples = 100;

struct EnvironmentOptions {
  EnvKind kind = EnvKind::kMujoco;
  // the cell's settings (ignored by the stand-in)
  skills::PhysicsMode physics = skills::PhysicsMode::kHybrid;
  bool high_quality = false;  // shadows and MSAA in the webcam renders
  // grasps sampled per candidate set: the paper's 100; fewer thins the funnel (65 brings the
  // cell's plannable count to the paper's 15.1 +- 3.3, docs/ARCHITECTURE.md, report)
  int funnel_samples = kPaperFunnelSamples;
  // take over executions and captures already made with the same inputs (MemoEnvironment);
  // false plays and renders everything (the results are the same)
  bool reuse = true;
};

// The factory of `options.kind`; the cell's model is loaded from models/cell.xml.
std::unique_ptr<loop::EnvironmentFactory> MakeEnvironmentFactory(const EnvironmentOptions& options);

}  // namespace replanbench::env
