#include "replanbench/common/provenance.h"

#include <openssl/opensslv.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/version.hpp>

namespace replanbench {

namespace {

std::mutex& VersionMutex() {
  static std::mutex m;
  return m;
}

std::map<std::string, std::string>& Versions() {
  static std::map<std::string, std::string> v;
  return v;
}

std::string RunCommand(const std::string& cmd) {
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return out;
  std::array<char, 256> buf;
  while (fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

// the data installed beside the binary: <prefix>/bin/replanbench reads <prefix>/share/replanbench
std::filesystem::path InstalledRoot() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path root = exe.parent_path().parent_path() / "share" / "replanbench";
  return fs::exists(root / "models" / "cell.xml", ec) ? root : fs::path();
}

}  // namespace

std::filesystem::path SourceRoot() {
  if (const char* env = std::getenv("REPLANBENCH_ROOT"); env && *env) return env;
  static const std::filesystem::path installed = InstalledRoot();
  if (!installed.empty()) return installed;
  return RB_SOURCE_DIR;
}

std::filesystem::path DataPath(const std::filesystem::path& relative) {
  return SourceRoot() / relative;
}

void RegisterLibraryVersion(const std::string& name, const std::string& version) {
  std::lock_guard<std::mutex> lock(VersionMutex());
  Versions()[name] = version;
}

Provenance CollectProvenance() {
  Provenance p;
  const std::string root = SourceRoot().string();
  p.git_revision = RunCommand("git -C '" + root + "' rev-parse HEAD 2>/dev/null");
  if (p.git_revision.empty()) {
    p.git_revision = "unknown";
  } else if (!RunCommand("git -C '" + root +
                         "' status --porcelain --untracked-files=no 2>/dev/null")
                  .empty()) {
    p.git_revision += "-dirty";
  }
#if defined(__clang__)
  p.compiler = "Clang " __clang_version__;
#elif defined(__GNUC__)
  p.compiler = "GCC " + std::to_string(__GNUC__) + "." + std::to_string(__GNUC_MINOR__) + "." +
               std::to_string(__GNUC_PATCHLEVEL__);
#else
  p.compiler = "unknown";
#endif
  char host[256] = {0};
  if (gethostname(host, sizeof(host) - 1) == 0) p.host = host;
  p.build_type = RB_BUILD_TYPE;
  {
    std::lock_guard<std::mutex> lock(VersionMutex());
    p.library_versions = Versions();
  }
  p.library_versions["opencv"] = CV_VERSION;
  p.library_versions["nlohmann_json"] = std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                        std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                                        std::to_string(NLOHMANN_JSON_VERSION_PATCH);
  p.library_versions["openssl"] = OPENSSL_VERSION_TEXT;
  return p;
}

}  // namespace replanbench
