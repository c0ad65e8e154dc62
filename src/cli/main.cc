// replanbench: simulation benchmark harness for VLM-driven replanning with dual correction.
#include <cstdio>
#include <exception>

#include "commands.h"
#include "replanbench/common/error.h"

namespace replanbench::cli {

int& ExitCode() {
  static int code = 0;
  return code;
}

}  // namespace replanbench::cli

int main(int argc, char** argv) {
  using namespace replanbench;
  CLI::App app{
      "replanbench: a MuJoCo benchmark harness for VLM-driven replanning with internal and\n"
      "external correction (Algorithm 1 of 'Replanning Human-Robot Collaborative Tasks with\n"
      "Vision-Language Models via Semantic and Physical Dual-Correction').\n"
      "Run 'replanbench COMMAND --help' for the options of each command."};
  app.require_subcommand(1);
  app.fallthrough();
  cli::AddVersionCommand(app);
  cli::AddInfoCommand(app);
  cli::AddRenderCommand(app);
  cli::AddCandidatesCommand(app);
  cli::AddExecuteCommand(app);
  cli::AddRunCommand(app);
  cli::AddAblateCommand(app);
  cli::AddVlmCommand(app);
  cli::AddReportCommand(app);
  cli::AddExportCommand(app);
  cli::AddMergeCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const SimError& e) {
    std::fprintf(stderr, "simulation error: %s\n", e.what());
    return 3;
  } catch (const StoreError& e) {
    std::fprintf(stderr, "results database error: %s\n", e.what());
    return 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return cli::ExitCode();
}
