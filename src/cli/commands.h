// The subcommands of the replanbench executable: each Add*Command registers one CLI11
// subcommand with one options struct and one run function, whose Exit is the process's (main
// maps it, and any exception, through ExitCodeOf / ExitStatusOf in common/exit_code.h).
// Option values are checked before anything loads; a bad one is an InputError naming the flag.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdint>
#include <string>

#include "replanbench/common/exit_code.h"

namespace replanbench::cli {

// How the subcommand that ran ended.
Exit& CommandExit();

// Installs SIGINT and SIGTERM handlers; the flag turns true on the first signal (a second one
// kills at once). For commands that stop cleanly between episodes.
const std::atomic<bool>* StopOnSignals();

// The command line the process was started with, each argument shell-quoted where needed.
const std::string& CommandLine();
void SetCommandLine(int argc, char** argv);

// The largest image side the render, execute and camera options accept, px.
inline constexpr int kMaxImageSide = 4096;

// An InputError "--FLAG: expected an integer in [LO, HI], found VALUE" unless lo <= value <= hi.
void RequireRange(const char* flag, long long value, long long lo, long long hi);

// Adds `--NAME` for an unsigned 64-bit integer (a seed): a negative, a fraction or a value past
// 2^64-1 is an InputError naming the flag and the value as written.
CLI::Option* AddSeedOption(CLI::App* sub, const std::string& name, std::uint64_t* seed,
                           const std::string& help);
// The same for a list of them (`--seeds 0 1 2`).
CLI::Option* AddSeedsOption(CLI::App* sub, const std::string& name,
                            std::vector<std::uint64_t>* seeds, const std::string& help);

void AddVersionCommand(CLI::App& app);
void AddInfoCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddCandidatesCommand(CLI::App& app);
void AddExecuteCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddCertifyCommand(CLI::App& app);
void AddAblateCommand(CLI::App& app);
void AddVlmCommand(CLI::App& app);
void AddReportCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddMergeCommand(CLI::App& app);
void AddVideoCommand(CLI::App& app);

}  // namespace replanbench::cli
