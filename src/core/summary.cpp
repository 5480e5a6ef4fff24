#include "core/summary.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28 with _GNU_SOURCE)
#include <fstream>
#include <random>

#include "core/error.hpp"
#include "core/log.hpp"

namespace fs = std::filesystem;

namespace softdeca {

void write_json_atomic(const fs::path& path, const Json& j) {
  const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << j.dump(2) << '\n';
    if (!out) throw std::runtime_error("write failed: " + tmp.string());
  }
  fs::rename(tmp, path);
}

Json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot open file");
  try {
    return Json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(path.string(), "", std::string("not valid JSON: ") + e.what());
  }
}

namespace {

/// `.NAME.WHAT-PID-N` beside `dir`: a hidden sibling on the same file system (renames stay atomic).
fs::path hidden_sibling(const fs::path& dir, const std::string& what) {
  std::random_device rd;
  return dir.parent_path() /
         ("." + dir.filename().string() + "." + what + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd() % 100000));
}

/// The folder commit() replaces: absolute, without "." / ".." / a trailing '/', and the target
/// of a symlink (the link stays, its folder's contents are replaced).
fs::path resolve_target(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  if (fs::is_symlink(p)) p = fs::canonical(p);
  return p;
}

/// Swap two directories in one step (Linux renameat2). False where the kernel or the file
/// system lacks it; other failures throw.
bool exchange_folders(const fs::path& a, const fs::path& b) {
#if defined(RENAME_EXCHANGE)
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return true;
  if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) return false;
  throw fs::filesystem_error("cannot swap output folders", a, b, std::error_code(errno, std::generic_category()));
#else
  (void)a;
  (void)b;
  return false;
#endif
}

}  // namespace

StagedOutput::StagedOutput(fs::path final_dir, Mode mode) : final_(std::move(final_dir)), mode_(mode) {
  if (fs::exists(final_) && !fs::is_directory(final_))
    throw InputError(final_.string(), "--out", "exists and is not a directory");
  target_ = resolve_target(final_);
  if (target_ == target_.root_path()) throw InputError(final_.string(), "--out", "is the root folder (expected a folder of its own)");
  if (mode_ == Mode::kFilesInFolder) {
    created_target_ = !fs::exists(target_);
    fs::create_directories(target_);
    std::random_device rd;
    staging_ = target_ / (".staging-" + std::to_string(::getpid()) + "-" + std::to_string(rd() % 100000));
  } else {
    if (fs::is_directory(target_) && !fs::is_empty(target_) && !fs::exists(target_ / "summary.json"))
      throw InputError(final_.string(), "--out",
                       "is a folder with files but no summary.json, i.e. not an earlier softdeca output; the command "
                       "replaces its --out folder as a whole (expected a new, empty or earlier output folder)");
    fs::create_directories(target_.parent_path());
    staging_ = hidden_sibling(target_, "staging");
  }
  fs::create_directories(staging_);
}

StagedOutput::~StagedOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  if (created_target_) fs::remove(target_, ec);  // only if still empty
}

void StagedOutput::commit() {
  if (mode_ == Mode::kFilesInFolder) move_files();
  else replace_folder();
  committed_ = true;
}

// No folder yet (or an empty one): one rename. Otherwise an atomic exchange where available,
// else old folder aside, new one in place. The old contents are removed last.
void StagedOutput::replace_folder() {
  std::error_code ec;
  fs::rename(staging_, target_, ec);
  if (!ec) return;
  if (ec != std::errc::directory_not_empty && ec != std::errc::file_exists)
    throw fs::filesystem_error("cannot move the output into place", staging_, target_, ec);
  fs::path old;
  if (exchange_folders(staging_, target_)) {
    old = staging_;  // now holds the previous folder
  } else {
    old = hidden_sibling(target_, "old");
    fs::rename(target_, old);
    fs::rename(staging_, target_, ec);
    if (ec) {
      fs::rename(old, target_);  // put the previous folder back
      throw fs::filesystem_error("cannot move the output into place", staging_, target_, ec);
    }
  }
  fs::remove_all(old, ec);
  if (ec) log::warn("could not remove the previous output %s (%s): delete it by hand", old.c_str(), ec.message().c_str());
}

void StagedOutput::move_files() {
  for (const auto& entry : fs::directory_iterator(staging_)) {
    const fs::path dest = target_ / entry.path().filename();
    std::error_code ec;
    if (fs::is_directory(dest) && entry.is_directory()) fs::remove_all(dest, ec);
    fs::rename(entry.path(), dest);
  }
  fs::remove_all(staging_);
}

}  // namespace softdeca
