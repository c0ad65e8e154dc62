// Subcommands of the replanbench executable. Each Add*Command registers one CLI11 subcommand
// with one options struct and one run function (house style, practice 14); the run function's
// return value becomes the process exit code.
#pragma once

#include <CLI/CLI.hpp>

namespace replanbench::cli {

// Exit code of the subcommand that ran.
int& ExitCode();

// The largest image side the render, execute and camera options accept, px (a 4096x4096 RGB
// frame with its depth buffer is about 130 MB; MuJoCo's offscreen buffer grows with it).
inline constexpr int kMaxImageSide = 4096;

// An InputError "--FLAG: expected an integer in [LO, HI], found VALUE" unless lo <= value <= hi.
void RequireRange(const char* flag, long long value, long long lo, long long hi);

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

}  // namespace replanbench::cli
