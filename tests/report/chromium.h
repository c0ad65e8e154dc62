// Headless Chromium for the report tests: the DOM of a page after its load handlers ran.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace replanbench::report::testing {

inline bool HaveChromium() { return std::system("command -v chromium >/dev/null 2>&1") == 0; }

// CI=true: the browser checks must run (scripts/setup installs chromium).
inline bool ChromiumRequired() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

// Skips the browser check where chromium is absent, and fails it instead under CI=true.
#define RB_REQUIRE_CHROMIUM()                                                               \
  do {                                                                                      \
    if (!::replanbench::report::testing::HaveChromium()) {                                  \
      if (::replanbench::report::testing::ChromiumRequired()) {                             \
        FAIL() << "chromium is not installed and CI=true: the browser check must run "      \
                  "(scripts/setup installs it)";                                            \
      }                                                                                     \
      GTEST_SKIP() << "chromium is not installed (apt-get install chromium); skipping the " \
                      "browser rendering check";                                            \
    }                                                                                       \
  } while (0)

inline std::string ChromiumFlags(const std::filesystem::path& profile) {
  return "--headless --no-sandbox --disable-gpu --disable-background-networking "
         "--disable-component-update --disable-sync --no-first-run --user-data-dir=" +
         profile.string();
}

// Loads `html` in headless Chromium (`--dump-dom`, profile under `work`) and returns the DOM
// text; nullopt when the command failed.
inline std::optional<std::string> DumpDom(const std::filesystem::path& html,
                                          const std::filesystem::path& work) {
  const std::filesystem::path dom = work / "dom.html";
  const std::string url = "file://" + std::filesystem::absolute(html).string();
  const std::string cmd = "chromium " + ChromiumFlags(work / "chromium-profile") + " --dump-dom '" +
                          url + "' > '" + dom.string() + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return std::nullopt;
  std::ifstream in(dom, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace replanbench::report::testing
