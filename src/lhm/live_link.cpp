// Live Link Face CSV takes (see live_link.hpp).
#include "lhm/live_link.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {
namespace {

constexpr double kOvershoot = 0.05;  ///< weights in [-0.05, 1.05] are clamped to 0..1

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

bool is_rotation_column(const std::string& name) {
  static const std::set<std::string> rot = {"HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch",
                                            "LeftEyeRoll", "RightEyeYaw", "RightEyePitch", "RightEyeRoll"};
  return rot.count(name) > 0;
}

/// HH:MM:SS of a timecode HH:MM:SS:FF(.mmm) as whole seconds; -1 if it is not one.
long whole_second(const std::string& tc) {
  int h = 0, m = 0, s = 0, f = 0;
  if (std::sscanf(tc.c_str(), "%d:%d:%d:%d", &h, &m, &s, &f) != 4) return -1;
  return 3600L * h + 60L * m + s;
}

/// Median number of rows per complete second (the first and last second are partial).
double measured_rate(const std::vector<long>& seconds) {
  std::map<long, int> per_second;
  for (long s : seconds)
    if (s >= 0) ++per_second[s];
  if (per_second.size() < 3) return 0.0;
  std::vector<int> counts;
  for (auto it = std::next(per_second.begin()); it != std::prev(per_second.end()); ++it) counts.push_back(it->second);
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
  return counts[counts.size() / 2];
}

}  // namespace

LiveLinkTake read_live_link_take(const std::filesystem::path& path, const LiveLinkOptions& o) {
  const std::string file = path.string();
  if (o.start < 0) throw InputError(file, "start", "got " + std::to_string(o.start) + " (expected start >= 0)");
  if (o.frames < 0) throw InputError(file, "frames", "got " + std::to_string(o.frames) + " (expected frames >= 0, 0: all)");
  if (o.stride < 1) throw InputError(file, "stride", "got " + std::to_string(o.stride) + " (expected stride >= 1)");
  std::ifstream in(path);
  if (!in) throw InputError(file, "", "cannot open Live Link Face CSV");
  std::string line;
  if (!std::getline(in, line)) throw InputError(file, "header", "empty file (expected Timecode,BlendShapeCount,...)");
  if (line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF) line = line.substr(3);  // UTF-8 BOM
  const auto header = split_cells(line);
  if (header.size() < 3 || header[0] != "Timecode" || header[1] != "BlendShapeCount")
    throw InputError(file, "header", "expected Live Link Face columns Timecode,BlendShapeCount,EyeBlinkLeft,...");

  LiveLinkTake take;
  std::vector<int> column_shape(header.size(), -1);
  std::array<bool, 52> covered{};
  int rotations = 0;
  for (std::size_t k = 2; k < header.size(); ++k) {
    if (is_rotation_column(header[k])) {
      ++rotations;
      continue;
    }
    const int s = arkit_index(header[k]);
    if (s < 0)
      throw InputError(file, "line 1, column " + std::to_string(k + 1),
                       "unknown column '" + header[k] + "' (expected ARKit blendshape names)");
    column_shape[k] = s;
    covered[s] = true;
  }
  if (rotations > 0)
    take.notes.push_back(std::to_string(rotations) + " head/eye rotation columns ignored (a blendshape rig has no head or eye pose)");
  std::string missing;  // all shapes without a column, for one message naming them
  int n_missing = 0;
  for (int s = 0; s < 52; ++s)
    if (!covered[s]) {
      missing += (n_missing++ ? ", " : "") + arkit_names()[s];
      if (!o.require_all_shapes) take.notes.push_back("no column for " + arkit_names()[s] + ": held at 0");
    }
  if (o.require_all_shapes && n_missing > 0)
    throw InputError(file, "header", "no column for " + std::to_string(n_missing) + " of the 52 ARKit shapes: " + missing +
                                         " (expected all 52; " + o.zero_option + " holds them at 0)");

  std::vector<long> seconds;
  int row = 0;
  long clamped = 0;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    const auto cells = split_cells(line);
    const std::string where = "line " + std::to_string(lineno);
    if (cells.size() != header.size())
      throw InputError(file, where, "has " + std::to_string(cells.size()) + " cells (expected " +
                                        std::to_string(header.size()) + " as in the header)");
    seconds.push_back(whole_second(cells[0]));
    const int r = row++;
    if (r < o.start || (r - o.start) % o.stride != 0) continue;
    if (o.frames > 0 && static_cast<int>(take.weights.size()) >= o.frames) continue;  // keep reading: the rate
    std::array<double, 52> w{};
    for (std::size_t k = 2; k < cells.size(); ++k) {
      if (column_shape[k] < 0) continue;
      const std::string at = where + ", column " + std::to_string(k + 1) + " (" + header[k] + ")";
      char* end = nullptr;
      const double x = std::strtod(cells[k].c_str(), &end);
      if (cells[k].empty() || *end != '\0' || !std::isfinite(x))
        throw InputError(file, at, "not a number: '" + cells[k] + "'");
      // ARKit's solver overshoots a little (a real take has 1.0033): clamp excursions up to
      // kOvershoot, count them; anything farther is not a weight.
      if (x < -kOvershoot || x > 1 + kOvershoot)
        throw InputError(file, at, "weight " + cells[k] + " (expected 0..1)");
      if (x < 0 || x > 1) ++clamped;
      w[column_shape[k]] = std::clamp(x, 0.0, 1.0);
    }
    take.weights.push_back(w);
    take.rows.push_back(r);
    take.lines.push_back(lineno);
  }
  if (take.weights.empty())
    throw InputError(file, "start", "no frame at start " + std::to_string(o.start) + " of " + std::to_string(row) +
                                        " rows (expected start < rows)");
  if (clamped > 0) take.notes.push_back(std::to_string(clamped) + " cells slightly outside 0..1 clamped");
  take.rows_per_second = measured_rate(seconds);
  return take;
}

}  // namespace softdeca::lhm
