// replanbench merge: combines the databases of the shards of one grid (ablate --shard K/N)
// into one run directory (store::MergeRuns).
#include <cstdio>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/store/store.h"

namespace replanbench::cli {
namespace {

struct MergeOptions {
  std::string out;
  std::vector<std::string> inputs;
};

Exit RunMerge(const MergeOptions& o) {
  std::vector<std::filesystem::path> inputs(o.inputs.begin(), o.inputs.end());
  Result<int> episodes = store::MergeRuns(inputs, o.out);
  if (!episodes) throw StoreError("merge: " + episodes.error().message);
  std::printf("merge: %zu shard run(s) -> %s/%s: %d episode(s)\n", inputs.size(), o.out.c_str(),
              store::kDatabaseFile, *episodes);
  std::printf("merge: tables: replanbench report --db %s --out DIR\n", o.out.c_str());
  return Exit::kDone;
}

}  // namespace

void AddMergeCommand(CLI::App& app) {
  auto o = std::make_shared<MergeOptions>();
  auto* sub = app.add_subcommand(
      "merge",
      "Merge the run directories of the shards of one grid (replanbench ablate --shard K/N) "
      "into one run directory. Refuses inputs made from different grids (grid hash), git "
      "revisions or schema versions, and an episode present in two inputs.");
  sub->add_option("--out", o->out, "new run directory for the merged run")->required();
  sub->add_option("shards", o->inputs, "shard run directories (or their run.sqlite)")
      ->required()
      ->check(CLI::ExistingPath);
  sub->callback([o] { CommandExit() = RunMerge(*o); });
}

}  // namespace replanbench::cli
