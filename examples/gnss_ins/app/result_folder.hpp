// SPDX-License-Identifier: MIT
// kf-gnss-ins's output folder as one unit: every file of a run is written into a hidden staging
// folder beside the target, and the staging folder becomes the target by one rename at the end.
// So the target holds either one run's complete set of files or none of the run's: never a mix
// of two runs, nor a half-written set. A target that already exists is replaced only with
// --force (it is moved aside, the new one renamed in, the old one then removed); otherwise it is
// refused before any work is done.
#pragma once

#include <stdlib.h>
#include <sys/stat.h>

#include <cerrno>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace gnss_ins::app {

/// An output folder that cannot be used: one line, exit code 2.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class result_folder {
 public:
  /// Checks the target and creates the staging folder beside it (and the target's parent if
  /// missing). Throws usage_error if the target exists and `replace` is false, or if it cannot be
  /// written.
  result_folder(const std::filesystem::path& target, bool replace)
      : target_(target), replace_(replace) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const std::string shown = target.string();
    if (target.filename().empty())
      throw usage_error("--out " + shown + ": give a folder name (without a trailing /)");
    if (fs::exists(fs::symlink_status(target, ec)) && !replace)
      throw usage_error("--out " + shown +
                        ": exists (from an earlier run?); choose another folder or add --force "
                        "to replace it");
    if (fs::exists(target, ec) && !fs::is_directory(target, ec))
      throw usage_error("--out " + shown + ": exists and is not a folder");
    fs::path parent = fs::absolute(target, ec).parent_path();
    fs::create_directories(parent, ec);
    if (ec)
      throw usage_error("--out " + shown + ": cannot create " + parent.string() + " (" +
                        ec.message() + ")");
    std::string pattern =
        (parent / ("." + target.filename().string() + ".staging.XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      const std::error_code why(errno, std::generic_category());
      throw usage_error("--out " + shown + ": cannot write in " + parent.string() + " (" +
                        why.message() + ")");
    }
    staging_ = pattern;
    // mkdtemp makes the folder private (0700); the results get the permissions of a folder the
    // user creates (0777 less the umask).
    const ::mode_t mask = ::umask(0);
    ::umask(mask);
    fs::permissions(staging_, static_cast<fs::perms>(0777 & ~mask), ec);
  }
  result_folder(const result_folder&) = delete;
  result_folder& operator=(const result_folder&) = delete;
  ~result_folder() {
    if (!done_) abort();
  }

  /// Where to write `file` of the run (inside the staging folder).
  std::filesystem::path path(const std::string& file) const { return staging_ / file; }

  /// Makes the staged folder the target: one rename, after moving an existing target aside (with
  /// --force; a target that appeared since the constructor's check is refused without it). If the
  /// rename fails, the old target is put back and the exception goes on.
  void commit() {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path aside;
    if (fs::exists(fs::symlink_status(target_, ec))) {
      if (!replace_)
        throw usage_error("--out " + target_.string() +
                          ": appeared while this run was computing; add --force to replace it");
      aside = staging_;
      aside += ".old";
      fs::rename(target_, aside);
    }
    try {
      fs::rename(staging_, target_);
    } catch (...) {
      if (!aside.empty()) fs::rename(aside, target_, ec);
      throw;
    }
    if (!aside.empty()) fs::remove_all(aside, ec);
    done_ = true;
  }

  /// Removes the staging folder; the target is as it was.
  void abort() {
    std::error_code ec;
    if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
    done_ = true;
  }

 private:
  std::filesystem::path target_, staging_;
  bool replace_ = false;
  bool done_ = false;
};

}  // namespace gnss_ins::app
