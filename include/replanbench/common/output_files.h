// A set of output files written all or nothing: each is written under a temporary name beside
// its target and renamed into place only when every one is complete, so a failed report or
// export (a full disk, an unwritable folder) leaves no partial file and no new one.
//
// Errors: a folder or file that cannot be made is a StoreError naming it with the errno text.
// Not thread-safe: one writer per set.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace replanbench {

class OutputFiles {
 public:
  // The files go into `dir` (made, with its parents, by Commit when absent).
  explicit OutputFiles(std::filesystem::path dir);
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;
  // Removes the temporary files of a set that was not committed.
  ~OutputFiles();

  // Writes `content` to a temporary file for `dir/name`; an InputError when it cannot.
  void Add(const std::string& name, const std::string& content);
  // Renames every file into place; returns the targets in the order they were added.
  std::vector<std::filesystem::path> Commit();

 private:
  void MakeDir();
  std::filesystem::path dir_;
  bool made_dir_ = false;
  bool created_dir_ = false;  // the folder did not exist: removed again when nothing lands
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> files_;  // tmp, target
};

}  // namespace replanbench
