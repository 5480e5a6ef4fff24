#pragma once
// summary.json and staged output folders.
//
// Every command writes its key figures to DIR/summary.json. Output is staged: files go into a
// hidden folder beside DIR and are moved into DIR only when the command succeeds, so bad input
// or a crash never leaves half-written results and never clobbers earlier ones.
#include <nlohmann/json.hpp>
#include <filesystem>
#include <string>

namespace softdeca {

using Json = nlohmann::ordered_json;

/// Write `j` to `path` atomically (temporary file + rename).
void write_json_atomic(const std::filesystem::path& path, const Json& j);

/// Read a JSON file; throws InputError naming the file on failure.
Json read_json(const std::filesystem::path& path);

/// A staged output folder. Write into staging(); commit() moves every staged file into the
/// final folder (created if missing, other files in it untouched). The destructor removes an
/// uncommitted staging folder.
class StagedOutput {
 public:
  explicit StagedOutput(std::filesystem::path final_dir);
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_dir() const { return final_; }
  std::filesystem::path path(const std::string& name) const { return staging_ / name; }
  void commit();

 private:
  std::filesystem::path final_, staging_;
  bool committed_ = false;
};

}  // namespace softdeca
