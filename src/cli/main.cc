// replanbench: simulation benchmark harness for VLM-driven replanning with dual correction.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "commands.h"
#include "replanbench/common/error.h"

namespace replanbench::cli {

int& ExitCode() {
  static int code = 0;
  return code;
}

void RequireRange(const char* flag, long long value, long long lo, long long hi) {
  if (value >= lo && value <= hi) return;
  throw InputError(std::string("--") + flag + ": expected an integer in [" + std::to_string(lo) +
                   ", " + std::to_string(hi) + "], found " + std::to_string(value));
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
  cli::AddCertifyCommand(app);
  cli::AddAblateCommand(app);
  cli::AddVlmCommand(app);
  cli::AddReportCommand(app);
  cli::AddExportCommand(app);
  cli::AddMergeCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are CLI11's "errors" with code 0; every other parse error (an unknown
    // subcommand or option, a missing value, a path that does not exist) is bad input: exit 2
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // a path the user gave that the file system cannot resolve (a symlink loop, no permission)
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
