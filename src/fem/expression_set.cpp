#include "fem/expression_set.hpp"

#include <cstdio>
#include <utility>

#include "core/error.hpp"
#include "lhm/live_link.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {
namespace {

struct Fixed {
  const char* name;
  const char* group;
  const char* weights;
};
const std::vector<Fixed>& fixed_expressions() {
  static const std::vector<Fixed> list = {
      {"smile_left", "single", "mouthSmileLeft=1"},
      {"jaw_half", "jaw", "jawOpen=0.5"},
      {"jaw_wide", "jaw", "jawOpen=1"},
      {"brow_inner_up", "single", "browInnerUp=1"},
      {"blink_left", "single", "eyeBlinkLeft=1"},
      {"cheek_puff", "single", "cheekPuff=1"},
      {"funnel", "single", "mouthFunnel=1"},
      {"pucker", "single", "mouthPucker=1"},
      {"frown_left", "single", "mouthFrownLeft=1"},
      {"sneer_left", "single", "noseSneerLeft=1"},
      {"jaw_left", "jaw", "jawLeft=0.5"},
      {"smile_both", "combination", "mouthSmileLeft=1, mouthSmileRight=1"},
      {"demo", "combination", "jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1"},
      {"jaw_wide_smile", "combination", "jawOpen=1, mouthSmileLeft=1, mouthSmileRight=1"},
      {"brow_squint", "combination", "browDownLeft=1, browDownRight=1, eyeSquintLeft=1, eyeSquintRight=1"},
      {"press_roll", "combination", "mouthPressLeft=1, mouthPressRight=1, mouthRollLower=0.5"},
      {"jaw_forward_close", "combination", "jawForward=0.5, mouthClose=0.3"},
      {"stretch_dimple", "combination", "mouthStretchLeft=0.7, mouthStretchRight=0.7, mouthDimpleLeft=0.5, mouthDimpleRight=0.5"},
      {"speech_o", "combination", "jawOpen=0.3, mouthFunnel=0.6, mouthPucker=0.4, mouthLowerDownLeft=0.3, mouthLowerDownRight=0.3"},
  };
  return list;
}

}  // namespace

const char* default_live_link_take() { return SOFTDECA_EXTERNAL_DATA_DIR "/MySlate_3_Jason_Millers_iPhone.csv"; }

lhm::LiveLinkOptions missing_shapes_options(const std::string& value, const std::string& option) {
  if (value != "error" && value != "zero")
    throw InputError("", option, "got '" + value + "' (expected error or zero)");
  lhm::LiveLinkOptions o;
  o.require_all_shapes = value == "error";
  o.zero_option = option + " zero";
  return o;
}

std::vector<NamedExpression> expression_set(const std::filesystem::path& take, std::vector<std::string>& notes,
                                            const std::string& missing_shapes, const std::string& option) {
  const lhm::LiveLinkOptions o = missing_shapes_options(missing_shapes, option);
  std::vector<NamedExpression> out;
  for (const Fixed& f : fixed_expressions())
    out.push_back({f.name, f.weights, lhm::parse_weights(f.weights, std::string("expression ") + f.name)});
  if (!std::filesystem::exists(take)) {
    notes.push_back("live_link skipped: " + take.string() + " not found");
    return out;
  }
  const lhm::LiveLinkTake frames = lhm::read_live_link_take(take, o);
  for (const std::string& n : frames.notes)
    if (n.rfind("no column for ", 0) == 0) notes.push_back("live_link: " + n);
  std::size_t best = 0;
  double best_sum = -1.0;
  for (std::size_t f = 0; f < frames.weights.size(); ++f) {
    double sum = 0.0;
    for (double x : frames.weights[f]) sum += x;
    if (sum > best_sum) best_sum = sum, best = f;
  }
  if (frames.weights.empty()) return out;
  const std::string frame = take.stem().string() + "#" + std::to_string(frames.rows[best]);
  out.push_back({"live_link", frame, frames.weights[best]});
  char sum_text[32];
  std::snprintf(sum_text, sizeof sum_text, "%.2f", best_sum);
  notes.push_back("live_link: " + frame + " (the frame with the largest weight sum, " + sum_text + ")");
  return out;
}

std::string expression_group(const std::string& name) {
  if (name == "live_link") return "live_link";
  for (const Fixed& f : fixed_expressions())
    if (name == f.name) return f.group;
  return "";
}

}  // namespace softdeca::fem
