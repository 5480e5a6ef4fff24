#pragma once
// The documented expression set of the head benchmarks and studies (`softdeca bench solve`,
// `softdeca study accuracy`): 11 single shapes and jaw motions, 8 combinations and one Live Link
// Face frame. One list, so every benchmark and study solves the same frames.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "lhm/live_link.hpp"

namespace softdeca::fem {

struct NamedExpression {
  std::string name;     ///< e.g. "smile_left", "live_link"
  std::string weights;  ///< as "name=value, ..." (lhm::parse_weights); a Live Link frame: "STEM#ROW"
  std::array<double, 52> w{};
};

/// The Live Link Face take the set draws its last frame from (shared/data/external).
const char* default_live_link_take();

/// The fixed set, in this order: smile_left, jaw_half, jaw_wide, brow_inner_up, blink_left,
/// cheek_puff, funnel, pucker, frown_left, sneer_left, jaw_left (single shapes and jaw motions),
/// smile_both, demo (jawOpen 0.5 + smile L/R), jaw_wide_smile, brow_squint, press_roll,
/// jaw_forward_close, stretch_dimple, speech_o (combinations), live_link (the frame of `take`
/// with the largest weight sum; skipped with a note when the file is absent). `notes` gets one
/// line on the Live Link frame. A take without a column for one of the 52 shapes is an InputError
/// naming them (lhm::read_live_link_take) unless `missing_shapes` is "zero" (held at 0, with a
/// note per shape); `option` is the caller's flag, named in the messages (missing_shapes_options).
std::vector<NamedExpression> expression_set(const std::filesystem::path& take, std::vector<std::string>& notes,
                                            const std::string& missing_shapes = "error",
                                            const std::string& option = "--missing-shapes");

/// Live Link reading options for the value of a command's `option` (e.g. "--missing-shapes"):
/// "error" (the default: a take without a column for one of the 52 shapes is bad input, the
/// message naming "OPTION zero" as the opt-out) or "zero" (held at 0, a note per shape);
/// InputError("", option, ...) for anything else.
lhm::LiveLinkOptions missing_shapes_options(const std::string& value, const std::string& option);

/// The group of an expression of the set: "single", "jaw", "combination" or "live_link".
std::string expression_group(const std::string& name);

}  // namespace softdeca::fem
