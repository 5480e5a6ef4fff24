// The 52 ARKit blendshape names, name lookup with the common spellings, and weight parsing.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

// Canonical order: Apple's ARFaceAnchor.BlendShapeLocation constants sorted by name, as the
// ARKit reference lists them and as most ARKit rigs (three.js, MediaPipe, Unity ARKit) index
// them. (Live Link Face CSVs use a grouped column order; map their headers with arkit_index.)
const std::array<std::string, 52>& arkit_names() {
  static const std::array<std::string, 52> names = {
      "browDownLeft",       "browDownRight",     "browInnerUp",       "browOuterUpLeft",
      "browOuterUpRight",   "cheekPuff",         "cheekSquintLeft",   "cheekSquintRight",
      "eyeBlinkLeft",       "eyeBlinkRight",     "eyeLookDownLeft",   "eyeLookDownRight",
      "eyeLookInLeft",      "eyeLookInRight",    "eyeLookOutLeft",    "eyeLookOutRight",
      "eyeLookUpLeft",      "eyeLookUpRight",    "eyeSquintLeft",     "eyeSquintRight",
      "eyeWideLeft",        "eyeWideRight",      "jawForward",        "jawLeft",
      "jawOpen",            "jawRight",          "mouthClose",        "mouthDimpleLeft",
      "mouthDimpleRight",   "mouthFrownLeft",    "mouthFrownRight",   "mouthFunnel",
      "mouthLeft",          "mouthLowerDownLeft", "mouthLowerDownRight", "mouthPressLeft",
      "mouthPressRight",    "mouthPucker",       "mouthRight",        "mouthRollLower",
      "mouthRollUpper",     "mouthShrugLower",   "mouthShrugUpper",   "mouthSmileLeft",
      "mouthSmileRight",    "mouthStretchLeft",  "mouthStretchRight", "mouthUpperUpLeft",
      "mouthUpperUpRight",  "noseSneerLeft",     "noseSneerRight",    "tongueOut"};
  return names;
}

namespace {

/// Lower-case key of a name: "eyeBlink_L", "EyeBlinkLeft", "eyeblinkleft" -> "eyeblinkleft".
std::string normalise(std::string_view name) {
  std::string s;
  for (char c : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::char_traits<char>::length(suffix);
    return s.size() > n && s.compare(s.size() - n, n, suffix) == 0;
  };
  if (ends_with("_l")) s = s.substr(0, s.size() - 2) + "left";
  else if (ends_with("_r")) s = s.substr(0, s.size() - 2) + "right";
  s.erase(std::remove(s.begin(), s.end(), '_'), s.end());
  return s;
}

/// Levenshtein edit distance (for "did you mean").
int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

int arkit_index(std::string_view name) {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const auto& n : arkit_names()) k.push_back(normalise(n));
    return k;
  }();
  const std::string key = normalise(name);
  for (std::size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return static_cast<int>(i);
  return -1;
}

/// The canonical name closest (edit distance on the normalised spelling) to `name`.
std::string nearest_arkit_name(std::string_view name) {
  const std::string key = normalise(name);
  int best = -1, best_d = 1 << 30;
  for (std::size_t i = 0; i < arkit_names().size(); ++i) {
    const int d = edit_distance(key, normalise(arkit_names()[i]));
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  return arkit_names()[best];
}

std::array<double, 52> parse_weights(const std::string& text, const std::string& source, const std::string& field) {
  std::array<double, 52> w{};
  std::array<bool, 52> seen{};
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item = trim(item);
    if (item.empty()) continue;  // tolerate "a=1," and ", ,"
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw InputError(source, field, "entry '" + item + "' is not NAME=VALUE (e.g. jawOpen=0.6)");
    const std::string name = trim(item.substr(0, eq));
    const std::string value = trim(item.substr(eq + 1));
    const int i = arkit_index(name);
    if (i < 0)
      throw InputError(source, field, "unknown ARKit blendshape '" + name + "' (did you mean '" +
                                              nearest_arkit_name(name) + "'? expected one of the 52 ARKit names)");
    if (seen[i]) throw InputError(source, field, "blendshape '" + arkit_names()[i] + "' given twice");
    char* end = nullptr;
    const double x = value.empty() ? 0.0 : std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size())
      throw InputError(source, field, "weight of '" + name + "' is not a number: '" + value + "'");
    if (!std::isfinite(x))
      throw InputError(source, field, "weight of '" + name + "' is not finite: '" + value + "' (expected 0..1)");
    if (x < 0.0 || x > 1.0)
      throw InputError(source, field, "weight of '" + name + "' is " + value + " (expected 0..1)");
    w[i] = x;
    seen[i] = true;
  }
  return w;
}

}  // namespace softdeca::lhm
