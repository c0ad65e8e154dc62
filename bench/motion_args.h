// The command line of the motion benches (bench_ceiling, bench_physics).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace replanbench::bench {

// The options of the motion benches (bench_ceiling, bench_physics): --seeds N, --first-seed N,
// --steps N, --no-regrasp, --no-tools, --verbose (where `verbose` is offered). A missing value or
// an unknown argument is reported on stderr and exits 2.
struct MotionArgs {
  int seeds = 0, first_seed = 1, steps = 5;
  bool regrasp = true, tools = true, verbose = false;
};
inline MotionArgs ParseMotionArgs(int argc, char** argv, int default_seeds, bool offers_verbose) {
  MotionArgs o;
  o.seeds = default_seeds;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: expected a value\n", a.c_str());
        std::exit(2);
      }
      return std::atoi(argv[++i]);
    };
    if (a == "--seeds") {
      o.seeds = next();
    } else if (a == "--first-seed") {
      o.first_seed = next();
    } else if (a == "--steps") {
      o.steps = next();
    } else if (a == "--no-regrasp") {
      o.regrasp = false;
    } else if (a == "--no-tools") {
      o.tools = false;
    } else if (offers_verbose && a == "--verbose") {
      o.verbose = true;
    } else {
      std::fprintf(stderr, "unknown argument '%s'\n", a.c_str());
      std::exit(2);
    }
  }
  return o;
}

}  // namespace replanbench::bench
