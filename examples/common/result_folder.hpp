// SPDX-License-Identifier: MIT
// The output folder of kf's apps (kf-hydrofoil, kf-gnss-ins) as one unit: every file of a run is
// written into a hidden staging folder beside the target, and the staging folder becomes the
// target by one rename at the end. So the target holds either one run's complete set of files or
// none of the run's: never a mix of two runs, nor a half-written set that looks finished (a
// crash, a SIGKILL or a failed write leaves at most a hidden `.NAME.staging.*` folder beside it).
// A target that already exists is replaced only when the caller says so (--force): it is moved
// aside, the new one renamed in, the old one then removed, and put back if the rename fails.
// Without it, it is refused before any work is done, and again at the end if it appeared during
// the run. On any failure the staging folder and every parent folder the run created go, unless
// the caller keeps it (keep(): an interrupted campaign's journal, for --resume), and a later run
// can adopt a kept staging folder (find_kept, and the constructor that takes it).
#pragma once

#include <stdlib.h>
#include <sys/stat.h>

#include <cerrno>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace kf_examples {

/// An output folder that cannot be used; the apps print it as one line and exit with code 2.
struct folder_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class result_folder {
 public:
  /// Checks the target and creates the staging folder beside it (and the target's missing
  /// parents). `option` names the command-line option in messages ("--out"). Throws folder_error
  /// if the target is not a folder, exists and `replace` is false, or cannot be created; nothing
  /// is left behind then.
  result_folder(const std::filesystem::path& target, bool replace, std::string option = "--out")
      : target_(target), option_(std::move(option)), replace_(replace) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const std::string shown = option_ + " " + target.string();
    if (target.filename().empty() || target.filename() == "." || target.filename() == "..")
      throw folder_error(shown + ": give a folder name (without a trailing /)");
    check_target("(from an earlier run?); choose another folder or add --force to replace it");
    const fs::path parent = fs::absolute(target, ec).parent_path();
    // The parents this run creates, deepest first, to remove them again if it fails.
    for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent, ec)) {
      const std::string why = ec ? ec.message() : "not a folder";
      remove_created();
      throw folder_error(shown + ": cannot create the folder (" + why + ")");
    }
    std::string pattern =
        (parent / ("." + target.filename().string() + ".staging.XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      const std::error_code why(errno, std::generic_category());
      remove_created();
      throw folder_error(shown + ": cannot create the folder in " + parent.string() + " (" +
                         why.message() + ")");
    }
    staging_ = pattern;
    // mkdtemp makes the folder private (0700); the results get the permissions of a folder the
    // user creates (0777 less the umask).
    const ::mode_t mask = ::umask(0);
    ::umask(mask);
    fs::permissions(staging_, static_cast<fs::perms>(0777 & ~mask), ec);
  }
  /// Adopts a staging folder that an interrupted run kept (find_kept) beside `target`; the
  /// target is checked as above. On failure the staging folder is kept again, with its work.
  result_folder(const std::filesystem::path& target, bool replace, std::string option,
                std::filesystem::path kept_staging)
      : target_(target), option_(std::move(option)), replace_(replace) {
    check_target("(the interrupted run's folder appeared since?); add --force to replace it");
    staging_ = std::move(kept_staging);
    keep_ = true;  // until it commits, the adopted work stays
  }

  /// The hidden staging folders beside `target` that hold `marker` (a kept run's journal).
  static std::vector<std::filesystem::path> find_kept(const std::filesystem::path& target,
                                                      const std::string& marker) {
    namespace fs = std::filesystem;
    std::error_code ec;
    std::vector<fs::path> found;
    const fs::path parent = fs::absolute(target, ec).parent_path();
    const std::string prefix = "." + target.filename().string() + ".staging.";
    for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string n = it->path().filename().string();
      if (n.rfind(prefix, 0) == 0 && n.size() == prefix.size() + 6 &&
          fs::is_directory(it->symlink_status()) && fs::is_regular_file(it->path() / marker, ec))
        found.push_back(it->path());
    }
    return found;
  }

  result_folder(const result_folder&) = delete;
  result_folder& operator=(const result_folder&) = delete;
  ~result_folder() {
    if (!done_ && !keep_) abort();
  }

  /// Leaves the staging folder (and the parents it needs) in place when this object goes,
  /// instead of removing it: an interrupted campaign's finished work, for a later run to adopt.
  void keep() noexcept { keep_ = true; }

  /// The staging folder, for messages.
  const std::filesystem::path& staging() const noexcept { return staging_; }

  /// Where to write `file` of the run (inside the staging folder).
  std::filesystem::path path(const std::string& file) const { return staging_ / file; }

  const std::filesystem::path& target() const noexcept { return target_; }

  /// Makes the staged folder the target: one rename, after moving an existing target aside (with
  /// `replace`; a target that appeared since the constructor's check is refused without it). If
  /// the rename fails, the old target is put back and the exception goes on.
  void commit() {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path aside;
    if (fs::exists(fs::symlink_status(target_, ec))) {
      if (!replace_)
        throw folder_error(option_ + " " + target_.string() +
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
    created_.clear();  // they hold the result now
    done_ = true;
    keep_ = false;
  }

  /// Removes the staging folder and the parents this run created; the target is as it was.
  void abort() {
    std::error_code ec;
    if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
    remove_created();
    done_ = true;
  }

 private:
  /// Refuses a target that exists and is not a folder, or exists and may not be replaced
  /// (`advice` follows "exists" in that message).
  void check_target(const char* advice) const {
    namespace fs = std::filesystem;
    std::error_code ec;
    const std::string shown = option_ + " " + target_.string();
    const bool exists = fs::exists(fs::symlink_status(target_, ec));
    if (exists && !fs::is_directory(target_, ec))
      throw folder_error(shown + ": exists and is not a folder");
    if (exists && !replace_) throw folder_error(shown + ": exists " + advice);
  }

  void remove_created() {
    std::error_code ec;
    for (const std::filesystem::path& p : created_) std::filesystem::remove(p, ec);  // if empty
    created_.clear();
  }

  std::filesystem::path target_, staging_;
  std::string option_;
  std::vector<std::filesystem::path> created_;
  bool replace_ = false;
  bool done_ = false;
  bool keep_ = false;
};

}  // namespace kf_examples
