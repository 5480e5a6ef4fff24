#include "fem/time_step_study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/format.hpp"
#include "core/timer.hpp"
#include "fem/accuracy_study.hpp"
#include "fem/head_solver.hpp"
#include "fem/time_integration.hpp"

namespace softdeca::fem {
namespace {

void check_design(const TimeStepDesign& d) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("time-step study: " + what); };
  if (!(d.frame_interval > 0.0) || !std::isfinite(d.frame_interval)) fail("frame interval must be > 0 s");
  if (d.frames < 1) fail("at least one output frame");
  if (!(d.damping >= 0.0) || !std::isfinite(d.damping)) fail("damping must be >= 0");
  if (!(d.stiffness_damping >= 0.0) || !std::isfinite(d.stiffness_damping)) fail("stiffness damping must be >= 0");
  if (!d.take.empty() && !(d.take_fps > 0.0 && std::isfinite(d.take_fps))) fail("a take needs a frame rate > 0");
  if (!(d.ramp >= 0.0) || !std::isfinite(d.ramp)) fail("ramp must be >= 0 s");
  if (d.reference_substeps < 1) fail("reference substeps must be >= 1");
  for (int k : d.substeps)
    if (k < 1 || k >= d.reference_substeps) fail("substeps must be in [1, reference substeps)");
  for (const std::string& s : d.schemes) time_scheme_from_name(s);  // std::invalid_argument on unknown
  time_scheme_from_name(d.reference_scheme);
}

/// The take's frames linear in time at t (the last frame held after the take's end).
std::array<double, 52> take_weights_at(const TimeStepDesign& d, double t) {
  const double f = std::max(0.0, t * d.take_fps);
  const std::size_t i = std::min(static_cast<std::size_t>(f), d.take.size() - 1);
  if (i + 1 >= d.take.size()) return d.take.back();
  const double s = f - static_cast<double>(i);
  std::array<double, 52> w{};
  for (int k = 0; k < 52; ++k) w[k] = (1.0 - s) * d.take[i][k] + s * d.take[i + 1][k];
  return w;
}

/// The response of one (scheme, K): the static equilibrium of w(0), then J frames of K steps each, step n at
/// t = n h with the weights w(t), every step started from the last valid state (its nodes).
TimeStepRun integrate(const lhm::HeadModel& head, const TimeStepDesign& d, const std::string& scheme, int substeps,
                      MPI_Comm comm, const std::function<void(const TimeStepRun&, int)>& frame_done) {
  TimeStepRun run;
  run.scheme = scheme;
  run.substeps = substeps;
  run.time_step = d.frame_interval / substeps;
  Timer build;
  HeadSolver solver(head, {"elasticity", "muscles", "jaw", "inertia"}, comm, "study accuracy");
  run.build_seconds = build.seconds();
  HeadMaterials materials;
  materials.inertia.scheme = scheme;
  materials.inertia.damping = d.damping;
  materials.inertia.stiffness_damping = d.stiffness_damping;
  materials.inertia.time_step = run.time_step;
  SolveControls controls;
  controls.start = SolveStart::kPrevious;
  solver.restart_sequence();
  const SampleResult start = solver.solve(materials, time_step_weights(d, 0.0), controls);  // t = 0: static
  if (!start.stats.valid)
    throw std::runtime_error("time-step study: the static state at t = 0 is not valid (" + start.stats.snes_reason + ")");
  std::optional<RowMatX3d> last = solver.node_positions();
  for (int j = 1; j <= d.frames; ++j) {
    MPI_Barrier(comm);
    Timer t;
    SampleResult r;
    for (int k = 1; k <= substeps; ++k) {
      const double t_step = ((j - 1) * substeps + k) * run.time_step;
      r = solver.solve(materials, time_step_weights(d, t_step), controls, last ? &*last : nullptr);
      run.newton_iterations += r.stats.newton_iterations;
      ++run.steps;
      if (r.stats.valid) last = solver.node_positions();
      else ++run.invalid_steps, last.reset();
    }
    run.seconds.push_back(t.seconds());
    run.skin.push_back(std::move(r.skin));
    run.valid.push_back(r.stats.valid);
    if (frame_done) frame_done(run, j - 1);
  }
  return run;
}

/// The static equilibrium of w(t_j) at every output time (one warm solve per frame).
TimeStepRun quasi_static(const lhm::HeadModel& head, const TimeStepDesign& d, MPI_Comm comm,
                         const std::function<void(const TimeStepRun&, int)>& frame_done) {
  TimeStepRun run;
  run.scheme = "quasi-static";
  Timer build;
  HeadSolver solver(head, {"elasticity", "muscles", "jaw"}, comm, "study accuracy");
  run.build_seconds = build.seconds();
  for (int j = 1; j <= d.frames; ++j) {
    MPI_Barrier(comm);
    Timer t;
    SampleResult r = solver.solve(HeadMaterials{}, time_step_weights(d, j * d.frame_interval));
    run.seconds.push_back(t.seconds());
    run.newton_iterations += r.stats.newton_iterations;
    ++run.steps;
    run.invalid_steps += r.stats.valid ? 0 : 1;
    run.skin.push_back(std::move(r.skin));
    run.valid.push_back(r.stats.valid);
    if (frame_done) frame_done(run, j - 1);
  }
  return run;
}

}  // namespace

std::array<double, 52> time_step_weights(const TimeStepDesign& d, double t) {
  if (!d.take.empty()) return take_weights_at(d, t);
  // min(1, t / ramp) w_target (ramp 0: w_target for t > 0)
  const double a = t <= 0.0 ? 0.0 : d.ramp > 0.0 ? std::min(1.0, t / d.ramp) : 1.0;
  std::array<double, 52> w{};
  for (int i = 0; i < 52; ++i) w[i] = a * d.target_weights[i];
  return w;
}

Json TimeStepDesign::to_json() const {
  Json change = take.empty() ? Json{{"target", target}, {"ramp_s", ramp}}
                             : Json{{"take", take_name}, {"take_frames", take.size()}, {"take_fps", take_fps}};
  return {{"level", level},
          {"layers", layers},
          {"change", change},
          {"frame_interval_s", frame_interval},
          {"frames", frames},
          {"duration_s", frames * frame_interval},
          {"damping_per_s", damping},
          {"stiffness_damping_s", stiffness_damping},
          {"schemes", schemes},
          {"substeps", substeps},
          {"reference", {{"scheme", reference_scheme},
                         {"substeps", reference_substeps},
                         {"time_step_s", frame_interval / reference_substeps}}}};
}

std::string TimeStepRun::label() const {
  if (substeps == 0) return scheme;
  return scheme + " h " + format_value("%.4g", 1e3 * time_step) + " ms";
}

std::vector<TimeStepRun> run_time_steps(const lhm::HeadModel& head, const TimeStepDesign& design, MPI_Comm comm,
                                        const TimeStepProgress& progress) {
  check_design(design);
  const std::size_t total = design.schemes.size() * design.substeps.size() + 2;
  std::vector<TimeStepRun> runs;
  auto report = [&](const TimeStepRun& r, int frame) {
    if (progress) progress(runs.size(), total, r, frame);
  };
  for (const std::string& scheme : design.schemes)
    for (int k : design.substeps) runs.push_back(integrate(head, design, scheme, k, comm, report));
  runs.push_back(quasi_static(head, design, comm, report));
  runs.push_back(integrate(head, design, design.reference_scheme, design.reference_substeps, comm, report));
  runs.back().reference = true;
  return runs;
}

std::vector<TimeStepRow> time_step_rows(const std::vector<TimeStepRun>& runs, const Eigen::VectorXi& region) {
  if (runs.empty() || !runs.back().reference) throw std::invalid_argument("time_step_rows: the reference must be the last run");
  const TimeStepRun& ref = runs.back();
  std::vector<TimeStepRow> rows;
  for (const TimeStepRun& r : runs) {
    TimeStepRow row;
    row.label = r.label();
    row.scheme = r.scheme;
    row.substeps = r.substeps;
    row.time_step_ms = 1e3 * r.time_step;
    row.reference = r.reference;
    row.frames = static_cast<int>(r.skin.size());
    row.invalid_steps = r.invalid_steps;
    std::vector<char> used(r.skin.size());
    double seconds = 0.0;
    for (std::size_t j = 0; j < r.skin.size(); ++j) {
      used[j] = r.valid[j] && ref.valid[j];
      row.valid_frames += r.valid[j] != 0;
      seconds += r.seconds[j];
    }
    row.ms_per_frame = r.skin.empty() ? 0.0 : 1e3 * seconds / static_cast<double>(r.skin.size());
    row.newton_per_step = r.steps ? static_cast<double>(r.newton_iterations) / r.steps : 0.0;
    row.face = skin_errors(r.skin, ref.skin, used, region).face;
    row.observed_order = std::numeric_limits<double>::quiet_NaN();
    rows.push_back(row);
  }
  // p = log2(e(h) / e(h/2)) for each run whose scheme also ran at twice the step (the reference
  // excluded: its error is 0 by definition).
  for (TimeStepRow& fine : rows) {
    if (fine.reference || fine.substeps == 0) continue;
    for (const TimeStepRow& coarse : rows)
      if (!coarse.reference && coarse.scheme == fine.scheme && 2 * coarse.substeps == fine.substeps &&
          coarse.face.mean > 0.0 && fine.face.mean > 0.0)
        fine.observed_order = std::log2(coarse.face.mean / fine.face.mean);
  }
  return rows;
}

TimeStepTables time_step_tables(const std::vector<TimeStepRow>& rows, const TimeStepDesign& design, int tets, int ranks) {
  TimeStepTables t;
  t.csv = "label,scheme,substeps,time_step_ms,ms_per_frame,newton_per_step,face_mean_mm,face_p95_mm,face_max_mm,"
          "observed_order,valid_frames,frames,invalid_steps,reference\n";
  const std::string h_ref = format_value("%.4g", 1e3 * design.frame_interval / design.reference_substeps);
  const std::string keyed = design.ramp > 0.0 ? "reached linearly at t = " + format_value("%.4g", 1e3 * design.ramp) + " ms"
                                              : std::string("held from t = 0+ (a step)");
  const std::string change =
      design.take.empty() ? "Static neutral at t = 0, `" + design.target + "` " + keyed
                          : "The Live Link Face take " + design.take_name + " (" + std::to_string(design.take.size()) + " frames at " +
                                format_value("%.4g", design.take_fps) + " fps, linear between frames), static at its first frame at t = 0";
  const std::string beta = design.stiffness_damping > 0.0
                               ? " and " + format_value("%.4g", 1e3 * design.stiffness_damping) + " ms stiffness-proportional"
                               : std::string();
  t.markdown = "## Time steps for sequences (effect inertia)\n\n" + change + ", damping " +
               format_value("%.4g", design.damping) + "/s" + beta + ", L" + std::to_string(design.level) + "-K" +
               std::to_string(design.layers) + " (" + std::to_string(tets) + " tets, " + std::to_string(ranks) +
               " rank(s)); skins compared at " + std::to_string(design.frames) + " output frames every " +
               format_value("%.4g", 1e3 * design.frame_interval) + " ms against " + design.reference_scheme + " at h = " + h_ref +
               " ms. Order: log2 of the error ratio between h and h/2 of one scheme (face mean).\n\n";
  t.markdown += "| run | h ms | ms / frame | Newton / step | face mean mm | p95 mm | max mm | order | valid frames |\n";
  t.markdown += "|---|---|---|---|---|---|---|---|---|\n";
  t.rows = Json::array();
  for (const TimeStepRow& r : rows) {
    const std::string order = std::isnan(r.observed_order) ? "" : format_value("%.2f", r.observed_order);
    t.csv += r.label + "," + r.scheme + "," + std::to_string(r.substeps) + "," + format_value("%.6g", r.time_step_ms) + "," +
             format_value("%.6g", r.ms_per_frame) + "," + format_value("%.4g", r.newton_per_step) + "," + format_value("%.6g", r.face.mean) + "," +
             format_value("%.6g", r.face.p95) + "," + format_value("%.6g", r.face.max) + "," + order + "," + std::to_string(r.valid_frames) +
             "," + std::to_string(r.frames) + "," + std::to_string(r.invalid_steps) + "," + (r.reference ? "1" : "0") + "\n";
    t.markdown += "| " + r.label + (r.reference ? " (reference)" : "") + " | " +
                  (r.substeps ? format_value("%.4g", r.time_step_ms) : std::string("-")) + " | " + format_value("%.4g", r.ms_per_frame) +
                  " | " + format_value("%.3g", r.newton_per_step) + " | " + format_value("%.4f", r.face.mean) + " | " + format_value("%.4f", r.face.p95) +
                  " | " + format_value("%.4f", r.face.max) + " | " + (order.empty() ? "-" : order) + " | " +
                  std::to_string(r.valid_frames) + "/" + std::to_string(r.frames) + " |\n";
    Json j = {{"label", r.label},
              {"scheme", r.scheme},
              {"substeps", r.substeps},
              {"time_step_ms", r.time_step_ms},
              {"ms_per_frame", r.ms_per_frame},
              {"newton_per_step", r.newton_per_step},
              {"face", r.face.json()},
              {"observed_order", std::isnan(r.observed_order) ? Json(nullptr) : Json(r.observed_order)},
              {"valid_frames", r.valid_frames},
              {"frames", r.frames},
              {"invalid_steps", r.invalid_steps},
              {"reference", r.reference}};
    t.rows.push_back(j);
  }
  t.markdown += "\nquasi-static: the static equilibrium of each frame's weights (no inertia; one warm solve per "
                "frame): its error is what inertia changes.\n";
  return t;
}

}  // namespace softdeca::fem
