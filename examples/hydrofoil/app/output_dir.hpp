// SPDX-License-Identifier: MIT
// The output folder of kf-hydrofoil, written all or nothing: the folder (and any missing parent)
// is created and probed before the long computation, the files are written into a hidden staging
// folder inside it and renamed into place at the end; on any failure what was created is removed.
#pragma once

#include <stdlib.h>

#include <cerrno>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "hydrofoil/runs/usage_error.hpp"

namespace hydrofoil::app {

class output_dir {
 public:
  /// Creates `target` if needed and a staging folder in it; throws usage_error when the folder
  /// cannot be created or written (nothing is left behind then).
  explicit output_dir(const std::filesystem::path& target) : target_(target) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const std::string shown = target.string();
    if (fs::exists(target, ec) && !fs::is_directory(target, ec))
      throw usage_error("--out " + shown + ": exists and is not a folder");
    // Remember which folders we create, deepest first, to remove them if the run fails.
    for (fs::path p = fs::absolute(target, ec); !p.empty() && !fs::exists(p, ec);
         p = p.parent_path()) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(target, ec);
    if (ec || !fs::is_directory(target)) {
      remove_created();
      throw usage_error("--out " + shown + ": cannot create the folder (" +
                        (ec ? ec.message() : std::string("not a folder")) + ")");
    }
    std::string pattern = (target / ".kf-hydrofoil.XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      const std::error_code why(errno, std::generic_category());
      remove_created();
      throw usage_error("--out " + shown + ": the folder is not writable (" + why.message() + ")");
    }
    staging_ = pattern;
  }
  output_dir(const output_dir&) = delete;
  output_dir& operator=(const output_dir&) = delete;
  ~output_dir() {
    if (!committed_) abort();
  }

  /// Where to write `file` now (inside the staging folder).
  std::filesystem::path staged(const std::string& file) {
    files_.push_back(file);
    return staging_ / file;
  }

  const std::filesystem::path& target() const { return target_; }

  /// Renames every staged file into the target folder (each rename atomic) and removes the
  /// staging folder. Throws std::filesystem::filesystem_error when a rename fails.
  void commit() {
    namespace fs = std::filesystem;
    for (const std::string& f : files_) fs::rename(staging_ / f, target_ / f);
    fs::remove(staging_);
    committed_ = true;
  }

  /// Removes the staging folder and the folders this run created.
  void abort() {
    std::error_code ec;
    if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
    staging_.clear();
    remove_created();
    committed_ = true;
  }

 private:
  void remove_created() {
    std::error_code ec;
    for (const std::filesystem::path& p : created_) std::filesystem::remove(p, ec);  // if empty
    created_.clear();
  }

  std::filesystem::path target_, staging_;
  std::vector<std::filesystem::path> created_;
  std::vector<std::string> files_;
  bool committed_ = false;
};

}  // namespace hydrofoil::app
