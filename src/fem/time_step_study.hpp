#pragma once
// Time steps for sequences (effect "inertia"), the sequence part of `softdeca study accuracy`
// (docs/accuracy-cost.md): the response to an expression change, from the static equilibrium of
// w(0) at t = 0, integrated by each scheme at each time step, compared on the skin against the
// same head integrated by a reference scheme at a much smaller step. The weights w(t) are
//   a keyed change:       w(t) = min(1, t / ramp) w_target    (ramp 0: a step, held from t = 0+)
//   a Live Link Face take: w(t) = (1 - s) w_i + s w_(i+1),  i + s = t fps  (frames linear in time,
//                          the last frame held)
//
//   output times  t_j = j dt_out, j = 1..J; a run with K substeps takes h = dt_out / K
//   error of run r at t_j, skin vertex v:   e_jv = |x^r_v(t_j) - x^ref_v(t_j)|   (mm)
//     over the face (not neck, scalp) and the output times where both are valid: mean, p95, max
//   observed order between h and h/2 of one scheme:   p = log2(e(h) / e(h/2))   (face mean)
//   cost: wall ms per output frame (its K time steps), on the ranks of the communicator
//
// Besides the schemes, "quasi-static": the static equilibrium of w(t_j) at every t_j (no inertia:
// what `softdeca simulate` gives without the effect), i.e. what inertia changes.
#include <mpi.h>

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/error_stats.hpp"
#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

struct TimeStepDesign {
  int level = 3, layers = 1;                 ///< resolution of the head (every run the same)
  std::string target = "mouthSmileLeft=1";   ///< the expression reached (parse_weights text)
  std::array<double, 52> target_weights{};   ///< its weights
  double ramp = 0.03;                        ///< s from neutral to the target, linear (0: a step)
  double frame_interval = 0.01;              ///< dt_out (s)
  int frames = 12;                           ///< J output frames (duration J dt_out)
  /// A Live Link Face take instead of the keyed change (empty: the keyed change): its frames
  /// from the first one used, at `take_fps` frames per second.
  std::vector<std::array<double, 52>> take;
  double take_fps = 0.0;
  std::string take_name;                     ///< "FILE from row R" (reports)
  double damping = 40.0;                     ///< mass-proportional damping alpha (1/s), every run
  double stiffness_damping = 0.0;            ///< stiffness-proportional damping beta (s), every run
  std::vector<std::string> schemes{"euler", "bdf2", "newmark"};  ///< time_scheme_names()
  std::vector<int> substeps{1, 2, 4};        ///< K: h = dt_out / K
  std::string reference_scheme = "bdf2";
  int reference_substeps = 16;
  Json to_json() const;
};

/// w(t) of the design (header): the keyed change or the take's frames linear in time.
std::array<double, 52> time_step_weights(const TimeStepDesign& design, double t);

/// One integration of the step response (or the quasi-static equilibrium).
struct TimeStepRun {
  std::string scheme;          ///< a time scheme name, or "quasi-static"
  int substeps = 0;            ///< K (0: quasi-static)
  double time_step = 0.0;      ///< h (s; 0: quasi-static)
  bool reference = false;
  std::vector<RowMatX3d> skin;   ///< per output frame, #S by 3 (skin detail layer on)
  std::vector<char> valid;       ///< per output frame: the frame's last step valid
  std::vector<double> seconds;   ///< per output frame, wall seconds of its steps
  int newton_iterations = 0;     ///< over every step
  int steps = 0;                 ///< time steps taken (quasi-static: solves)
  int invalid_steps = 0;         ///< steps whose state was not valid (inertia restarted there)
  double build_seconds = 0.0;    ///< the HeadSolver of this run's effects
  /// "bdf2 h 2.5 ms", "quasi-static".
  std::string label() const;
};

/// Called after each output frame: (runs done, runs in all, the run, output frame index).
using TimeStepProgress = std::function<void(std::size_t, std::size_t, const TimeStepRun&, int)>;

/// Every scheme x substeps run, the quasi-static run, and the reference last. `head` at the
/// design's resolution; effects elasticity, muscles, jaw (+ inertia); default materials.
/// std::invalid_argument on a design outside its ranges (the CLI checks first).
std::vector<TimeStepRun> run_time_steps(const lhm::HeadModel& head, const TimeStepDesign& design, MPI_Comm comm,
                                        const TimeStepProgress& progress);

/// A row of the time-step table.
struct TimeStepRow {
  std::string label, scheme;
  int substeps = 0;
  double time_step_ms = 0.0, ms_per_frame = 0.0, newton_per_step = 0.0;
  ErrorStats face;                 ///< against the reference (face vertices, valid output frames)
  double observed_order = 0.0;     ///< log2(e(2h)/e(h)) against the same scheme's next coarser run; NaN if none
  int valid_frames = 0, frames = 0, invalid_steps = 0;
  bool reference = false;
};

/// `region`: #S face region label per skin vertex (FaceRegions::skin). The reference last in `runs`.
std::vector<TimeStepRow> time_step_rows(const std::vector<TimeStepRun>& runs, const Eigen::VectorXi& region);

/// time_steps.csv (one row per run), the Markdown section, the JSON rows.
struct TimeStepTables {
  std::string csv, markdown;
  Json rows;
};
TimeStepTables time_step_tables(const std::vector<TimeStepRow>& rows, const TimeStepDesign& design, int tets, int ranks);

}  // namespace softdeca::fem
