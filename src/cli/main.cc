// replanbench: simulation benchmark harness for VLM-driven replanning with dual correction.
#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>

#include "commands.h"
#include "replanbench/common/error.h"

namespace replanbench::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnStopSignal(int) {
  g_stop = true;
  // a second signal kills at once: every finished step is already committed
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

// the value of a seed flag: the digits of an unsigned 64-bit integer, nothing else
std::uint64_t ParseSeed(const std::string& flag, const std::string& text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw InputError(flag +
                     ": expected an unsigned 64-bit integer (0 to 18446744073709551615), "
                     "found \"" +
                     text + "\"");
  }
  return value;
}

std::string& CommandLineText() {
  static std::string text;
  return text;
}

}  // namespace

const std::string& CommandLine() { return CommandLineText(); }

void SetCommandLine(int argc, char** argv) {
  std::string& text = CommandLineText();
  text = "replanbench";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMN"
                                         "OPQRSTUVWXYZ0123456789-_./=:,+@%") == std::string::npos;
    if (plain) {
      text += " " + a;
      continue;
    }
    text += " '";
    for (char c : a) text += c == '\'' ? std::string("'\\''") : std::string(1, c);
    text += "'";
  }
}

Exit& CommandExit() {
  static Exit exit = Exit::kDone;
  return exit;
}

const std::atomic<bool>* StopOnSignals() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  return &g_stop;
}

CLI::Option* AddSeedOption(CLI::App* sub, const std::string& name, std::uint64_t* seed,
                           const std::string& help) {
  return sub
      ->add_option_function<std::string>(
          name, [name, seed](const std::string& text) { *seed = ParseSeed(name, text); }, help)
      ->default_str(std::to_string(*seed));
}

CLI::Option* AddSeedsOption(CLI::App* sub, const std::string& name,
                            std::vector<std::uint64_t>* seeds, const std::string& help) {
  return sub->add_option_function<std::vector<std::string>>(
      name,
      [name, seeds](const std::vector<std::string>& texts) {
        for (const std::string& t : texts) seeds->push_back(ParseSeed(name, t));
      },
      help);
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
  cli::SetCommandLine(argc, argv);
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
  cli::AddVideoCommand(app);
  // the one place that catches: every command's exceptions become exit codes here
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are CLI11's "errors" with code 0; every other parse error (an unknown
    // subcommand or option, a missing value, a path that does not exist) is bad input
    return app.exit(e) == 0 ? ExitCodeOf(Exit::kDone) : ExitCodeOf(Exit::kInput);
  } catch (...) {
    const ExitStatus status = ExitStatusOf(std::current_exception());
    std::fprintf(stderr, "%s\n", status.message.c_str());
    return ExitCodeOf(status.exit);
  }
  return ExitCodeOf(cli::CommandExit());
}
