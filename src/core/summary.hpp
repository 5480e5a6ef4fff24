#pragma once
// summary.json and staged output folders.
//
// Every command writes its key figures to DIR/summary.json. Output is staged: files go into a
// hidden folder beside DIR, and DIR is replaced by it as a whole only when the command got to the
// end (commit), so bad input or a crash never leaves half-written results, never clobbers earlier
// ones, and never mixes files of two runs. The rule for the commands is in docs/user-guide.md.
#include <nlohmann/json.hpp>
#include <filesystem>
#include <string>

namespace softdeca {

using Json = nlohmann::ordered_json;

/// Write `j` to `path` atomically (temporary file + rename).
void write_json_atomic(const std::filesystem::path& path, const Json& j);

/// Read a JSON file; throws InputError naming the file on failure.
Json read_json(const std::filesystem::path& path);

/// A staged output folder: write into staging(), then commit().
///
/// Mode::kReplaceFolder (the default; the folder belongs to the command): commit() puts the
/// staging folder in place of the final folder as a whole, so files of an earlier run that this
/// run did not write are gone. Where the kernel and file system support it (Linux >= 3.15, local
/// file systems) the swap is one atomic renameat2(RENAME_EXCHANGE) and a reader sees either the
/// old folder or the new one. Elsewhere it is two renames: the old folder to `.NAME.old-PID-N`,
/// the staging folder to NAME; a process killed between them leaves no NAME, and the old and
/// new folders under those hidden names beside it. Either way the old contents are removed last
/// (a kill then leaves a hidden sibling to delete by hand). To guard against `--out .` or
/// `--out $HOME`, an existing folder is replaced only if it is empty or holds a summary.json
/// (an earlier softdeca output); otherwise the constructor throws InputError.
///
/// Mode::kFilesInFolder (for a command whose --out is a file, e.g. `blendshapes --out F.obj`):
/// the staging folder is a hidden folder inside the final folder, and commit() renames each
/// staged file over its namesake; other files in the folder stay.
///
/// The destructor removes an uncommitted staging folder: the final folder is then untouched.
class StagedOutput {
 public:
  enum class Mode { kReplaceFolder, kFilesInFolder };
  explicit StagedOutput(std::filesystem::path final_dir, Mode mode = Mode::kReplaceFolder);
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_dir() const { return final_; }
  std::filesystem::path path(const std::string& name) const { return staging_ / name; }
  void commit();

 private:
  void replace_folder();
  void move_files();

  std::filesystem::path final_;   ///< as given (for messages)
  std::filesystem::path target_;  ///< absolute, normalised, symlinks resolved: what commit() replaces
  std::filesystem::path staging_;
  Mode mode_;
  bool created_target_ = false;  ///< kFilesInFolder created the final folder (removed again if uncommitted and empty)
  bool committed_ = false;
};

}  // namespace softdeca
