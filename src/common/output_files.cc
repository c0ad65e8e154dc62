#include "replanbench/common/output_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "replanbench/common/error.h"

namespace replanbench {

namespace fs = std::filesystem;

namespace {

std::string Why(int err) { return std::strerror(err); }

// writes all of `content` to a new file `path`; errno on failure, 0 on success
int WriteAll(const fs::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      return err;
    }
    done += static_cast<std::size_t>(n);
  }
  // a full disk may only show when the data is flushed
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const int err = errno;
    ::close(fd);
    return err;
  }
  return ::close(fd) == 0 ? 0 : errno;
}

}  // namespace

OutputFiles::OutputFiles(fs::path dir) : dir_(std::move(dir)) {}

OutputFiles::~OutputFiles() {
  std::error_code ec;
  for (const auto& [tmp, target] : files_) fs::remove(tmp, ec);
  if (created_dir_) fs::remove(dir_, ec);  // only when empty
}

void OutputFiles::MakeDir() {
  if (made_dir_) return;
  std::error_code ec;
  const bool existed = fs::is_directory(dir_, ec);
  if (!existed) {
    fs::create_directories(dir_, ec);
    if (ec) throw StoreError(dir_.string() + ": cannot create the output folder: " + ec.message());
  }
  made_dir_ = true;
  created_dir_ = !existed;
}

void OutputFiles::Add(const std::string& name, const std::string& content) {
  MakeDir();
  const fs::path target = dir_ / name;
  const fs::path tmp = dir_ / ("." + name + ".tmp." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove(tmp, ec);
  if (const int err = WriteAll(tmp, content); err != 0) {
    fs::remove(tmp, ec);
    throw StoreError(target.string() + ": cannot write the output file: " + Why(err) +
                     " (nothing was written)");
  }
  files_.emplace_back(tmp, target);
}

std::vector<fs::path> OutputFiles::Commit() {
  MakeDir();
  std::vector<fs::path> targets;
  for (const auto& [tmp, target] : files_) {
    if (::rename(tmp.c_str(), target.c_str()) != 0) {
      throw StoreError(target.string() +
                       ": cannot rename the output file into place: " + Why(errno));
    }
    targets.push_back(target);
  }
  files_.clear();
  created_dir_ = false;
  return targets;
}

}  // namespace replanbench
