#pragma once
// Expression sequences of head scenes: the `[sequence]` table of `softdeca simulate`.
//
//   [sequence]                      a Live Link Face take (lhm/live_link.hpp)
//   file = "take.csv"               relative to the scene file
//   fps = 60                        rows per second (default: measured from the timecodes)
//   start = 0                       first data row used
//   frames = 0                      at most this many frames (0: all)
//   stride = 1                      every stride-th row
//
//   [sequence]                      a procedural sequence: weights interpolated linearly between keys
//   fps = 30                        frames per second
//   keys = [ { time = 0.0, weights = "" },
//            { time = 0.5, weights = "jawOpen=1" } ]    times in s, increasing; frames at k / fps
//
// Each frame becomes a HeadFrame frame_NNNNNN with its time (s, from the first frame).
#include <array>
#include <filesystem>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "fem/sample_api.hpp"

namespace softdeca::fem {

struct SequenceFrames {
  std::vector<std::array<double, 52>> weights;
  std::vector<double> times;       ///< seconds from the first frame, increasing
  double fps = 0;                  ///< frames per second of the source (take rows or keys' rate)
  std::string source;              ///< the take's path, or "keys"
  std::vector<std::string> notes;  ///< what was ignored (rotation columns, shapes without a column)
};

/// Weights of one frame: a string "jawOpen=0.5, mouthSmileLeft=1" or a table {jawOpen = 0.5}.
std::array<double, 52> parse_frame_weights(const toml::node& n, const std::string& file, const std::string& field);

/// Parses the [sequence] table of `scene_file` (a sweep spec: one [[sequences]] table, `where` =
/// "sequences[i]", without its name). InputError(file, "WHERE.KEY", ...) on bad input
/// (unknown keys, both or neither of file and keys, fps <= 0, times not increasing, a take the
/// reader rejects: lhm::read_live_link_take names its line and column). A take without a column
/// for one of the 52 shapes is rejected too, unless missing_shapes = "zero" holds them at 0.
SequenceFrames parse_sequence(const toml::table& sequence, const std::filesystem::path& scene_file,
                              const std::string& where = "sequence");

class HeadSolver;

/// One frame of a sequence (`softdeca simulate` and the sweep's sequences): one
/// HeadSolver::solve, or, with `substeps` K > 1 and the last frame's weights, K time steps with
/// the weights linear from `previous_weights` to `weights` (each step starting from the last
/// when controls.start is "previous"). The result is the last step's; its stats' Newton
/// iterations, load steps, cutbacks and seconds are the sums over the steps. `previous`: the
/// last frame's nodes (#N by 3) or null.
SampleResult solve_sequence_frame(HeadSolver& solver, const HeadMaterials& materials,
                                  const std::array<double, 52>& weights, const std::array<double, 52>* previous_weights,
                                  int substeps, const SolveControls& controls, const RowMatX3d* previous);

}  // namespace softdeca::fem
