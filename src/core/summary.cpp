#include "core/summary.hpp"

#include <unistd.h>

#include <fstream>
#include <random>

#include "core/error.hpp"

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

StagedOutput::StagedOutput(fs::path final_dir) : final_(std::move(final_dir)) {
  if (fs::exists(final_) && !fs::is_directory(final_))
    throw InputError(final_.string(), "--out", "exists and is not a directory");
  fs::path parent = fs::absolute(final_).parent_path();
  fs::create_directories(parent);
  std::random_device rd;
  staging_ = parent / ("." + final_.filename().string() + ".staging-" + std::to_string(::getpid()) +
                       "-" + std::to_string(rd() % 100000));
  fs::create_directories(staging_);
}

StagedOutput::~StagedOutput() {
  std::error_code ec;
  if (!committed_) fs::remove_all(staging_, ec);
}

void StagedOutput::commit() {
  fs::create_directories(final_);
  for (const auto& entry : fs::directory_iterator(staging_)) {
    const fs::path dest = final_ / entry.path().filename();
    std::error_code ec;
    if (fs::is_directory(dest) && entry.is_directory()) fs::remove_all(dest, ec);
    fs::rename(entry.path(), dest);
  }
  fs::remove_all(staging_);
  committed_ = true;
}

}  // namespace softdeca
