// softdeca study KIND --out DIR ...: studies of the head FEM that take minutes to hours, with
// progress and ETA, writing DIR/summary.json and DIR/table.md. Each kind is one entry of
// studies() below (name, help, options, run), so `study accuracy` is one more entry.
//   stability  the hard cases of fem/stability.hpp (docs/stability.md) on the template at
//              --level / --layers: per case status, Newton iterations, cutbacks, min det F,
//              inverted tets, energy check, time.
//   accuracy   fem/accuracy_study.hpp (docs/accuracy-cost.md): the skin error of FEM settings,
//              the linear rig and trained networks against the finest FEM, against wall ms per
//              frame; also accuracy.csv, accuracy.md and accuracy.png (jobs/plot_accuracy.py).
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "cli/command.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/rank0.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "fem/accuracy_study.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/head_solver.hpp"
#include "fem/materials/registry.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/stability.hpp"
#include "fem/template_cache.hpp"
#include "fem/time_integration.hpp"
#include "fem/time_step_study.hpp"
#include "lhm/live_link.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"
#include "softdeca/infer/rig.hpp"
#include "train/metrics.hpp"

namespace softdeca::cli {
namespace {

/// One study kind: registers its options on its sub-subcommand, runs after parsing.
struct Study {
  const char* name;
  const char* help;
  std::function<void(CLI::App*)> options;
  std::function<int(CLI::App*)> run;
};

// ---- study stability ----------------------------------------------------------------------

struct StabilityArgs {
  std::string out, cache;
  int level = lhm::TemplateOptions{}.level;
  int layers = lhm::TemplateOptions{}.layers;
  bool quick = false;
  bool mouth_cut = false;  // lhm::ModelOptions::mouth_cut
  bool skins = false;      // write each case's output skin, DIR/skins/CASE.obj
  std::string cases;       // comma-separated case names of the set ("" = all of it)
};
StabilityArgs& stability_args() {
  static StabilityArgs a;
  return a;
}

/// The template at the study's resolution (fem/template_cache.hpp).
lhm::HeadModel study_head(const StabilityArgs& a) {
  lhm::ModelOptions options;
  options.mouth_cut = a.mouth_cut;
  return fem::cached_template(a.level, a.layers, a.cache, "study", options);
}

std::string stability_table(const std::vector<fem::StabilityOutcome>& rows, const std::string& title) {
  std::string t = "# " + title + "\n\n";
  t += "| case | group | status | ok | start | Newton its | load steps | cutbacks | min det F | inverted tets | E solution / E rest | rig share | dV fat % | dV skin % | dV skin rig % | s | reason |\n";
  t += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& o : rows) {
    std::string why;
    const bool ok = fem::stability_ok(o, &why);
    const std::string ratio = o.energy_rest != 0.0 ? format_value("%.3g", o.energy_solution / o.energy_rest) : "-";
    t += "| " + o.name + " | " + o.group + " | " + o.status + " | " + (ok ? "yes" : "NO: " + why) + " | " + o.start + " | " +
         std::to_string(o.newton_iterations) + " | " + std::to_string(o.load_steps) + " | " +
         std::to_string(o.cutbacks) + " | " + format_value("%.3g", o.min_det_F) + " | " + std::to_string(o.inverted_tets) +
         " | " + ratio + " | " + format_value("%.3f", o.rig_share) + " | " + format_value("%.3f", o.fat_volume_change_percent) + " | " +
         format_value("%.3f", o.skin_volume_change_percent) + " | " + format_value("%.3f", o.linear_skin_volume_change_percent) + " | " +
         format_value("%.1f", o.seconds) + " | " +
         (o.valid ? "" : o.reason) + " |\n";
  }
  return t;
}

std::vector<std::string> split_list(const std::string& text);  // "a, b,c" -> {a, b, c}

/// The quick or the full set, or the cases of it that --cases names (in the set's order).
std::vector<fem::StabilityCase> stability_case_selection(const StabilityArgs& a) {
  const auto set = a.quick ? fem::quick_stability_cases() : fem::stability_cases();
  if (a.cases.empty()) return set;
  const std::vector<std::string> names = split_list(a.cases);
  for (const std::string& n : names)
    if (std::none_of(set.begin(), set.end(), [&](const fem::StabilityCase& c) { return c.name == n; }))
      throw InputError("", "--cases", "unknown case '" + n + "' in the " + (a.quick ? "quick" : "full") +
                                          " set (docs/stability.md lists them)");
  std::vector<fem::StabilityCase> out;
  for (const fem::StabilityCase& c : set)
    if (std::find(names.begin(), names.end(), c.name) != names.end()) out.push_back(c);
  if (out.empty()) throw InputError("", "--cases", "empty (expected case names, comma-separated)");
  return out;
}

int run_stability(CLI::App* sub) {
  const StabilityArgs& a = stability_args();
  check_option(fem::scene_parameter("head", "level"), a.level, "--level");
  check_option(fem::scene_parameter("head", "layers"), a.layers, "--layers");
  fem::PetscSession petsc(sub->remaining());
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::optional<StagedOutput> staged;
  rank0_check(MPI_COMM_WORLD, [&] { staged.emplace(a.out); });  // bad --out: exit 2 on every rank, before any work
  Timer total;
  const auto cases = stability_case_selection(a);  // unknown names: exit 2 before any work
  const lhm::HeadModel model = study_head(a);
  fem::StabilitySolvers solvers(model, MPI_COMM_WORLD, "study stability");  // one per effect list
  const std::string rig = fem::imported_rig_file();  // the full set's imported cases
  const std::string imported = a.quick ? "not in the quick set" : rig.empty() ? "skipped: file absent" : rig;
  if (!a.quick) log::info("study stability: imported rig: %s", imported.c_str());
  log::info("study stability: %zu cases, level %d, %d layers, %d tets, %d rank(s)", cases.size(), a.level, a.layers,
            model.tets.mesh.num_tets(), size);
  std::vector<fem::StabilityOutcome> rows;
  Json cases_json = Json::array();
  int ok_count = 0, valid_count = 0;
  Timer solving;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fem::StabilityOutcome o = fem::run_stability_case(solvers.for_case(cases[k]), cases[k]);
    std::string why;
    const bool ok = fem::stability_ok(o, &why);
    ok_count += ok;
    valid_count += o.valid;
    Json j = o.to_json();
    j["ok"] = ok;
    if (!ok) j["not_ok_because"] = why;
    cases_json.push_back(j);
    rows.push_back(o);
    const double per_case = solving.seconds() / static_cast<double>(k + 1);
    log::info("[%zu/%zu] %-28s %-7s %3d Newton, %d cutbacks, min det F %.3g, %lld inverted, %.1f s; ETA %.0f s",
              k + 1, cases.size(), o.name.c_str(), o.status.c_str(), o.newton_iterations, o.cutbacks, o.min_det_F,
              o.inverted_tets, o.seconds, per_case * static_cast<double>(cases.size() - k - 1));
  }
  Json summary;
  summary["study"] = "stability";
  summary["level"] = a.level;
  summary["layers"] = a.layers;
  summary["mouth_cut"] = a.mouth_cut;
  summary["tets"] = model.tets.mesh.num_tets();
  summary["ranks"] = size;
  summary["case_set"] = a.quick ? "quick" : "full";
  summary["cases_total"] = static_cast<long long>(cases.size());
  summary["cases_ok"] = ok_count;
  summary["cases_valid"] = valid_count;
  summary["material"] = fem::MaterialParams{}.model;
  // -softdeca_inversion_barrier (materials/inversion_barrier.cpp): null when off.
  const fem::InversionBarrier barrier = fem::inversion_barrier_from_options();
  summary["inversion_barrier"] = barrier.threshold > 0.0 ? Json{{"threshold", barrier.threshold}, {"stiffness", barrier.stiffness}}
                                                         : Json(nullptr);
  summary["solver"] = solvers.report();
  summary["solver_build_seconds"] = solvers.build_seconds();
  summary["imported_rig"] = imported;
  summary["one_vs_two_ranks"] = "not run by the study: run it under mpiexec -n 2 and compare (ctest study_stability_ranks_check does for the quick set)";
  summary["cases"] = cases_json;
  summary["wall_seconds"] = total.seconds();
  const std::string title = "Stability study: template level " + std::to_string(a.level) + ", " +
                            std::to_string(a.layers) + " layer(s), " + std::to_string(model.tets.mesh.num_tets()) +
                            " tets, " + std::to_string(size) + " rank(s): " + std::to_string(ok_count) + "/" +
                            std::to_string(cases.size()) + " ok, " + std::to_string(valid_count) + " valid";
  const std::string table = stability_table(rows, title);
  if (rank == 0) {
    std::printf("%s", table.c_str());
    write_json_atomic(staged->path("summary.json"), summary);
    std::ofstream(staged->path("table.md")) << table;
    if (a.skins) {  // e.g. to compare 1 and 2 ranks vertex by vertex (docs/stability.md)
      std::filesystem::create_directories(staged->path("skins"));
      for (const auto& o : rows) write_obj(staged->path("skins") / (o.name + ".obj"), o.skin);
    }
    staged->commit();
  }
  log::info("study stability: %d/%zu ok, %d valid, %.0f s (%s)", ok_count, cases.size(), valid_count, total.seconds(),
            a.out.c_str());
  return ok_count == static_cast<int>(cases.size()) ? kExitOk : kExitFailure;
}

// ---- study accuracy -----------------------------------------------------------------------

struct AccuracyArgs {
  std::string out, cache, live_link = fem::default_live_link_take();
  std::string reference = "5:2", resolutions = "3:1,3:2,4:1,4:2,5:1", base = "4:2";
  std::string tolerances = "1e-3,1e-6,1e-9", solvers = "cg-gamg,mumps";
  std::string frames = "smile_left,jaw_wide,brow_inner_up,demo,speech_o,live_link";
  double reference_tolerance = 1e-9;
  std::vector<std::string> models;
  bool quick = false;
  bool mouth_cut = false;  // lhm::ModelOptions::mouth_cut, every FEM setting
  // Time steps for sequences (fem/time_step_study.hpp); sequence = "off" skips them.
  std::string sequence = "3:1", sequence_target = "mouthSmileLeft=1", sequence_schemes = "euler,bdf2,newmark";
  std::string sequence_substeps = "1,2,4", sequence_reference = "bdf2:16", sequence_take;
  int sequence_frames = 12, sequence_take_start = 0;
  double sequence_interval = 0.01, sequence_damping = 40.0, sequence_ramp = 0.03;
  double sequence_take_fps = 0.0, sequence_stiffness_damping = 0.0;
  std::string missing_shapes = "error";  // a take (--live-link, --sequence-take) without a shape column: error or zero
};
AccuracyArgs& accuracy_args() {
  static AccuracyArgs a;
  return a;
}

/// The --quick design (CI): level 2 and 3 against a level-4 reference, one layer, two frames.
void apply_quick(CLI::App* sub, AccuracyArgs& a) {
  auto unset = [&](const char* option) { return sub->count(option) == 0; };
  if (unset("--reference")) a.reference = "4:1";
  if (unset("--resolutions")) a.resolutions = "2:1,3:1";
  if (unset("--base")) a.base = "3:1";
  if (unset("--tolerances")) a.tolerances = "1e-3";
  if (unset("--solvers")) a.solvers = "";
  if (unset("--frames")) a.frames = "smile_left,brow_inner_up";
  if (unset("--sequence")) a.sequence = "2:1";
  if (unset("--sequence-frames")) a.sequence_frames = 4;
  if (unset("--sequence-substeps")) a.sequence_substeps = "1,2";
  if (unset("--sequence-reference")) a.sequence_reference = "bdf2:8";
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (char c : text + ",") {
    if (c == ',') {
      const auto b = item.find_first_not_of(' '), e = item.find_last_not_of(' ');
      if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
      item.clear();
    } else {
      item += c;
    }
  }
  return out;
}

/// "L:K" -> (level, layers), each in its scene key's range.
std::pair<int, int> parse_resolution(const std::string& text, const std::string& option) {
  const auto colon = text.find(':');
  std::size_t used_l = 0, used_k = 0;
  int level = 0, layers = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    level = std::stoi(text.substr(0, colon), &used_l);
    layers = std::stoi(text.substr(colon + 1), &used_k);
  } catch (const std::exception&) {
    throw InputError("", option, "got '" + text + "', expected LEVEL:LAYERS, e.g. 4:2");
  }
  if (used_l != colon || used_k != text.size() - colon - 1)
    throw InputError("", option, "got '" + text + "', expected LEVEL:LAYERS, e.g. 4:2");
  check_option(fem::scene_parameter("head", "level"), level, option + " level");
  check_option(fem::scene_parameter("head", "layers"), layers, option + " layers");
  return {level, layers};
}

/// A tolerance of the study: in [1e-12, 1e-1].
double parse_tolerance(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double t = 0.0;
  try {
    t = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(t >= 1e-12 && t <= 1e-1))
    throw InputError("", option, "got '" + text + "', expected a tolerance in [1e-12, 1e-1]");
  return t;
}

/// The design from the options; InputError (exit 2) for any value out of range, and for a grid
/// resolution finer than the reference in level or layers.
fem::AccuracyDesign accuracy_design(const AccuracyArgs& a) {
  fem::AccuracyDesign d;
  const auto ref = parse_resolution(a.reference, "--reference");
  if (!(a.reference_tolerance >= 1e-12 && a.reference_tolerance <= 1e-1))
    throw InputError("", "--reference-tolerance", "got " + fem::format_number(a.reference_tolerance) +
                     ", expected a tolerance in [1e-12, 1e-1]");
  d.reference = {ref.first, ref.second, a.reference_tolerance, "auto"};
  d.resolutions.clear();
  for (const std::string& r : split_list(a.resolutions)) d.resolutions.push_back(parse_resolution(r, "--resolutions"));
  d.base = parse_resolution(a.base, "--base");
  d.tolerances.clear();
  for (const std::string& t : split_list(a.tolerances)) d.tolerances.push_back(parse_tolerance(t, "--tolerances"));
  d.solvers.clear();
  for (const std::string& s : split_list(a.solvers)) {
    fem::check_linear_solver_name(s, "", "--solvers");
    d.solvers.push_back(s);
  }
  auto finer_than_reference = [&](const std::pair<int, int>& r) { return r.first > ref.first || r.second > ref.second; };
  for (const auto& r : d.resolutions)
    if (finer_than_reference(r))
      throw InputError("", "--resolutions", "L" + std::to_string(r.first) + "-K" + std::to_string(r.second) +
                       " is finer than the reference " + a.reference + " (expected level and layers <= the reference's)");
  if (finer_than_reference(d.base))
    throw InputError("", "--base", "finer than the reference " + a.reference + " (expected level and layers <= the reference's)");
  return d;
}

/// A positive integer of a comma list or "SCHEME:K" in [1, 4096].
int parse_count(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  int k = 0;
  try {
    k = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || k < 1 || k > 4096)
    throw InputError("", option, "got '" + text + "', expected an integer in [1, 4096]");
  return k;
}

/// A time scheme name of fem::time_scheme_names().
std::string parse_scheme(const std::string& text, const std::string& option) {
  const auto& names = fem::time_scheme_names();
  if (std::find(names.begin(), names.end(), text) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw InputError("", option, "unknown time scheme '" + text + "' (expected one of: " + known + ")");
  }
  return text;
}

/// The take of --sequence-take into `d`: the frames from --sequence-take-start that the study's
/// duration needs (plus one to interpolate to), at --sequence-take-fps or the take's measured rate.
void read_sequence_take(const AccuracyArgs& a, fem::TimeStepDesign& d) {
  if (!(a.sequence_take_fps >= 0.0 && a.sequence_take_fps <= 1000.0))
    throw InputError("", "--sequence-take-fps", "got " + fem::format_number(a.sequence_take_fps) + ", expected [0, 1000] (0: measured)");
  if (a.sequence_take_start < 0)
    throw InputError("", "--sequence-take-start", "got " + std::to_string(a.sequence_take_start) + ", expected >= 0");
  lhm::LiveLinkOptions o = fem::missing_shapes_options(a.missing_shapes, "--missing-shapes");
  o.start = a.sequence_take_start;
  lhm::LiveLinkTake take = lhm::read_live_link_take(a.sequence_take, o);  // InputError naming the file
  for (const std::string& n : take.notes) log::info("study accuracy: %s: %s", a.sequence_take.c_str(), n.c_str());
  d.take_fps = a.sequence_take_fps > 0.0 ? a.sequence_take_fps : take.rows_per_second;
  if (!(d.take_fps > 0.0))
    throw InputError(a.sequence_take, "--sequence-take-fps", "the take is too short to measure its frame rate: give it");
  const auto needed = static_cast<std::size_t>(std::ceil(d.frames * d.frame_interval * d.take_fps)) + 1;
  if (take.weights.size() > needed) take.weights.resize(needed);
  d.take = std::move(take.weights);
  d.take_name = std::filesystem::path(a.sequence_take).filename().string() + " from row " + std::to_string(a.sequence_take_start);
  if (d.take.size() < needed)
    log::info("study accuracy: %s has %zu of the %zu frames the sequence spans; its last frame is held", d.take_name.c_str(),
              d.take.size(), needed);
}

/// The time-step design from the --sequence* options (nullopt: --sequence off); InputError (exit
/// 2) for any value out of range.
std::optional<fem::TimeStepDesign> time_step_design(const AccuracyArgs& a) {
  if (a.sequence == "off") return std::nullopt;
  fem::TimeStepDesign d;
  std::tie(d.level, d.layers) = parse_resolution(a.sequence, "--sequence");
  d.target = a.sequence_target;
  d.target_weights = lhm::parse_weights(a.sequence_target, "", "--sequence-target");
  if (a.sequence_frames < 1 || a.sequence_frames > 1000)
    throw InputError("", "--sequence-frames", "got " + std::to_string(a.sequence_frames) + ", expected [1, 1000]");
  d.frames = a.sequence_frames;
  if (!(a.sequence_interval > 0.0 && a.sequence_interval <= 1.0))
    throw InputError("", "--sequence-interval", "got " + fem::format_number(a.sequence_interval) + ", expected (0, 1] s");
  d.frame_interval = a.sequence_interval;
  if (!(a.sequence_damping >= 0.0 && a.sequence_damping <= 1e4))
    throw InputError("", "--sequence-damping", "got " + fem::format_number(a.sequence_damping) + ", expected [0, 1e4] 1/s");
  d.damping = a.sequence_damping;
  if (!(a.sequence_ramp >= 0.0 && a.sequence_ramp <= 10.0))
    throw InputError("", "--sequence-ramp", "got " + fem::format_number(a.sequence_ramp) + ", expected [0, 10] s (0: a step)");
  d.ramp = a.sequence_ramp;
  if (!(a.sequence_stiffness_damping >= 0.0 && a.sequence_stiffness_damping <= 10.0))
    throw InputError("", "--sequence-stiffness-damping",
                     "got " + fem::format_number(a.sequence_stiffness_damping) + ", expected [0, 10] s");
  d.stiffness_damping = a.sequence_stiffness_damping;
  if (!a.sequence_take.empty()) read_sequence_take(a, d);
  d.schemes.clear();
  for (const std::string& s : split_list(a.sequence_schemes)) d.schemes.push_back(parse_scheme(s, "--sequence-schemes"));
  const auto colon = a.sequence_reference.find(':');
  if (colon == std::string::npos)
    throw InputError("", "--sequence-reference", "got '" + a.sequence_reference + "', expected SCHEME:SUBSTEPS, e.g. bdf2:16");
  d.reference_scheme = parse_scheme(a.sequence_reference.substr(0, colon), "--sequence-reference");
  d.reference_substeps = parse_count(a.sequence_reference.substr(colon + 1), "--sequence-reference");
  d.substeps.clear();
  for (const std::string& k : split_list(a.sequence_substeps)) {
    d.substeps.push_back(parse_count(k, "--sequence-substeps"));
    if (d.substeps.back() >= d.reference_substeps)
      throw InputError("", "--sequence-substeps", "got " + k + ", expected fewer than the reference's " +
                       std::to_string(d.reference_substeps) + " substeps (--sequence-reference)");
  }
  if (d.schemes.empty() || d.substeps.empty())
    throw InputError("", d.schemes.empty() ? "--sequence-schemes" : "--sequence-substeps", "empty (or --sequence off)");
  return d;
}

/// The frames named in `list` ("all": the whole set), in the set's order.
std::vector<fem::NamedExpression> accuracy_frames(const AccuracyArgs& a, std::vector<std::string>& notes) {
  const std::vector<fem::NamedExpression> set = fem::expression_set(a.live_link, notes, a.missing_shapes, "--missing-shapes");
  const std::vector<std::string> names = split_list(a.frames);
  if (names.empty()) throw InputError("", "--frames", "empty (expected names of the expression set, or all)");
  if (names.size() == 1 && names[0] == "all") return set;
  std::vector<fem::NamedExpression> out;
  for (const std::string& n : names) {
    auto it = std::find_if(set.begin(), set.end(), [&](const fem::NamedExpression& e) { return e.name == n; });
    if (it == set.end()) {
      std::string known;
      for (const auto& e : set) known += (known.empty() ? "" : ", ") + e.name;
      throw InputError("", "--frames", "unknown frame '" + n + "' (expected all or some of: " + known + ")");
    }
    out.push_back(*it);
  }
  return out;
}

/// A trained network (softdeca train's folder or model.sdm) as a point: the inference library's
/// positions for each frame, on the template's identity (neutral + 52 deltas) and the default
/// materials; ms = median of repeated evaluations (one core).
fem::AccuracyPoint model_point(const std::string& arg, const lhm::HeadModel& head,
                               const std::vector<fem::NamedExpression>& frames) {
  namespace fs = std::filesystem;
  const fs::path file = fs::is_directory(arg) ? fs::path(arg) / "model.sdm" : fs::path(arg);
  const auto model = train::load_model(file.string());
  const long long V = head.skin.V.rows();
  if (static_cast<long long>(model->num_vertices()) != V)
    throw InputError(file.string(), "num_vertices", std::to_string(model->num_vertices()) +
                     " (expected the template skin's " + std::to_string(V) + ": a model of the template topology)");
  softdeca::infer::Context ctx(model);
  Eigen::VectorXf neutral(3 * V);
  softdeca::infer::MatrixXfR deltas(52, 3 * V);
  for (long long v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) {
      neutral(3 * v + c) = static_cast<float>(head.skin.V(v, c));
      for (int s = 0; s < 52; ++s) deltas(s, 3 * v + c) = static_cast<float>(head.blendshapes.deltas[s](v, c));
    }
  ctx.set_identity(neutral, deltas);
  const fem::HeadMaterials m;
  const std::vector<std::pair<std::string, double>> named = {
      {"fat.youngs_kpa", m.fat.youngs_kpa},       {"fat.poisson", m.fat.poisson},
      {"fat.density", m.fat.density},             {"muscle.youngs_kpa", m.muscle.youngs_kpa},
      {"muscle.poisson", m.muscle.poisson},       {"muscle.density", m.muscle.density},
      {"muscle_strength", m.muscle_strength},     {"fat_targeting", m.fat_targeting}};
  std::vector<std::pair<std::string, double>> known;
  for (const auto& p : named)
    if (model->material_index(p.first) >= 0) known.push_back(p);
  ctx.set_material(known);
  fem::AccuracyPoint p;
  p.label = "model:" + (fs::is_directory(arg) ? fs::path(arg).filename().string() : file.stem().string());
  p.kind = "model";
  p.factor = "network";
  Json hyper = Json::array();
  for (const auto& l : model->file().hyper) hyper.push_back(l.W.rows());
  Json main = Json::array();
  for (const auto& l : model->file().main) main.push_back(l.out);
  p.settings = {{"model", file.string()}, {"K", model->num_corrections()}, {"hyper_widths", hyper},
                {"main_widths", main}, {"theta", model->file().theta_size()}};
  for (const fem::NamedExpression& e : frames) {
    std::vector<float> w(e.w.begin(), e.w.end());
    std::vector<double> ms;
    const float* x = nullptr;
    Timer all;
    for (int k = 0; k < 200 && (k < 5 || all.seconds() < 0.5); ++k) {
      Timer t;
      x = ctx.evaluate(w);
      ms.push_back(1e3 * t.seconds());
    }
    std::sort(ms.begin(), ms.end());
    p.ms.push_back(ms[ms.size() / 2]);
    RowMatX3d skin(V, 3);
    for (long long v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) skin(v, c) = x[3 * v + c];
    p.skin.push_back(skin);
    p.valid.push_back(skin.allFinite());
  }
  return p;
}

/// STEM.png from STEM.csv (accuracy, time_steps) by jobs/plot_accuracy.py; "" when drawn, else why not.
std::string plot_accuracy(const std::filesystem::path& dir, const std::string& stem, const std::string& title) {
  const std::string python = "/usr/bin/python3", script = SOFTDECA_ACCURACY_PLOT_SCRIPT;
  if (!std::filesystem::exists(python) || !std::filesystem::exists(script)) return "no /usr/bin/python3 or " + script;
  std::string quoted_title;
  for (char c : title) quoted_title += c == '\'' ? std::string("'\\''") : std::string(1, c);
  const std::string cmd = python + " '" + script + "' '" + (dir / (stem + ".csv")).string() + "' '" +
                          (dir / (stem + ".png")).string() + "' '" + quoted_title + "'";
  const int rc = std::system(cmd.c_str());
  if (rc != 0 || !std::filesystem::exists(dir / (stem + ".png")))
    return "jobs/plot_accuracy.py failed (exit " + std::to_string(rc) + "; python3-matplotlib missing?)";
  return "";
}

/// The sequence part of the study: the step response by every scheme and time step against the
/// reference integration, at the design's resolution (from CACHE/L<l>-K<k> when given), with the
/// same model options (the mouth cut) as the frames' FEM settings; `applied` gets what they did.
fem::TimeStepTables run_time_step_study(const fem::TimeStepDesign& d, const std::string& cache, int ranks,
                                        const lhm::ModelOptions& model_options, Json& applied) {
  const std::string res = "L" + std::to_string(d.level) + "-K" + std::to_string(d.layers);
  const lhm::HeadModel head =
      fem::cached_template(d.level, d.layers, cache.empty() ? std::filesystem::path() : std::filesystem::path(cache) / res,
                           "study accuracy", model_options, &applied);
  // ETA: a run costs about its time steps (the quasi-static run: one solve per frame, about a step each).
  double steps_total = d.frames * (1.0 + d.reference_substeps), steps_done = 0.0;
  for (int k : d.substeps) steps_total += static_cast<double>(d.schemes.size()) * d.frames * k;
  Timer solving;
  const auto progress = [&](std::size_t done, std::size_t all, const fem::TimeStepRun& run, int frame) {
    steps_done += run.substeps ? run.substeps : 1;
    const double eta = solving.seconds() / steps_done * std::max(0.0, steps_total - steps_done);
    log::info("[time steps %zu/%zu, frame %d/%d] %-22s %7.0f ms%s; ETA %.0f s", done + 1, all, frame + 1, d.frames,
              run.label().c_str(), 1e3 * run.seconds.back(), run.valid.back() ? "" : " INVALID", eta);
  };
  const std::vector<fem::TimeStepRun> runs = fem::run_time_steps(head, d, MPI_COMM_WORLD, progress);
  const fem::FaceRegions regions = fem::face_regions(head);
  return fem::time_step_tables(fem::time_step_rows(runs, regions.skin), d, head.tets.mesh.num_tets(), ranks);
}

int run_accuracy(CLI::App* sub) {
  AccuracyArgs& a = accuracy_args();
  if (a.quick) apply_quick(sub, a);
  const fem::AccuracyDesign design = accuracy_design(a);  // bad options: exit 2 before anything
  const std::optional<fem::TimeStepDesign> time_steps = time_step_design(a);
  for (const std::string& m : a.models)
    if (!std::filesystem::exists(m)) throw InputError(m, "--model", "no such file or folder (expected a softdeca train folder or model.sdm)");
  fem::PetscSession petsc(sub->remaining());
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::vector<std::string> notes;
  std::vector<fem::NamedExpression> frames;
  rank0_check(MPI_COMM_WORLD, [&] { frames = accuracy_frames(a, notes); });
  if (rank != 0) frames = accuracy_frames(a, notes);
  // Trained networks first: a model of another topology is bad input (exit 2, nothing written).
  // The template's skin and rig do not depend on the resolution (checked against the FEM's below).
  Timer total;
  lhm::HeadModel rig_head;
  std::vector<fem::AccuracyPoint> model_points;
  if (!a.models.empty()) {
    lhm::TemplateOptions opt;
    opt.level = design.reference.level;
    lhm::build_template_geometry(rig_head, opt);
    lhm::build_template_blendshapes(rig_head);
    for (const std::string& m : a.models) {
      rank0_check(MPI_COMM_WORLD, [&] { model_points.push_back(model_point(m, rig_head, frames)); });
      log::info("study accuracy: %s, %.3f ms per frame", m.c_str(), model_points.empty() ? 0.0 : model_points.back().ms[0]);
    }
  }
  std::optional<StagedOutput> staged;
  rank0_check(MPI_COMM_WORLD, [&] { staged.emplace(a.out); });
  const std::vector<fem::FemSetting> settings = design.settings();
  log::info("study accuracy: %zu FEM settings x %zu frames, reference %s, %d rank(s)", settings.size(), frames.size(),
            design.reference.label().c_str(), size);

  // ETA: a setting's solves cost about its tet count, 4^level * layers.
  auto weight = [](const fem::FemSetting& s) { return std::pow(4.0, s.level) * s.layers; };
  double weight_total = 0.0, weight_done = 0.0;
  for (const auto& s : settings) weight_total += weight(s) * static_cast<double>(frames.size());
  Timer solving;
  const auto progress = [&](std::size_t done, std::size_t all, const fem::FemRun& run, std::size_t f) {
    weight_done += weight(run.setting);
    const double eta = solving.seconds() / weight_done * (weight_total - weight_done);
    log::info("[setting %zu/%zu, frame %zu/%zu] %-22s %-14s %7.0f ms, %2d Newton (%s)%s; ETA %.0f s", done + 1, all, f + 1,
              frames.size(), run.setting.label().c_str(), frames[f].name.c_str(), 1e3 * run.seconds.back(),
              run.stats.back().newton_iterations, run.stats.back().start.c_str(), run.stats.back().valid ? "" : " INVALID", eta);
  };
  lhm::HeadModel head;
  const std::vector<fem::FemRun> runs = fem::run_fem_settings(settings, frames, a.cache, MPI_COMM_WORLD, progress, &head,
                                                              lhm::ModelOptions{a.mouth_cut});
  const fem::FemRun& reference = runs.back();
  std::vector<char> frame_used;
  for (const auto& st : reference.stats) frame_used.push_back(st.valid);
  const fem::FaceRegions regions = fem::face_regions(head);

  std::vector<fem::AccuracyPoint> points = fem::fem_points(runs, design);
  points.push_back(fem::linear_rig_point(head, frames));
  if (!a.models.empty() && (rig_head.skin.V.rows() != head.skin.V.rows() ||
                            (rig_head.skin.V - head.skin.V).cwiseAbs().maxCoeff() > 1e-6))
    throw std::runtime_error("study accuracy: the template skin of the networks' rig differs from the FEM's");
  for (auto& p : model_points) points.push_back(std::move(p));
  std::vector<fem::PointErrors> errors;
  std::vector<double> cost, error;
  std::vector<char> exclude;
  for (const auto& p : points) {
    errors.push_back(fem::skin_errors(p.skin, reference.skin, frame_used, regions.skin));
    cost.push_back(fem::ms_per_frame(p, frame_used));
    error.push_back(errors.back().face.mean);
    exclude.push_back(!p.candidate);
  }
  const std::vector<char> pareto = fem::pareto_front(cost, error, exclude);
  const std::vector<fem::ConvergenceStep> convergence = fem::convergence_steps(runs, design, frame_used, regions.skin);
  int used = 0;
  for (char u : frame_used) used += u != 0;
  const std::string title = "Accuracy against time: reference " + design.reference.label() + " (" +
                            std::to_string(reference.tets) + " tets), " + std::to_string(used) + "/" +
                            std::to_string(frames.size()) + " frames, " + std::to_string(size) + " rank(s)";
  const fem::AccuracyTables tables = fem::accuracy_tables(points, errors, pareto, convergence, frames, frame_used, title);

  Json summary;
  summary["study"] = "accuracy";
  summary["mouth_cut"] = a.mouth_cut;
  summary["design"] = a.quick ? "quick" : "options";
  summary["reference"] = design.reference.to_json();
  summary["reference"]["label"] = design.reference.label();
  summary["reference"]["tets"] = reference.tets;
  summary["reference"]["dofs"] = reference.dofs;
  summary["ranks"] = size;
  summary["frames"] = Json::array();
  for (std::size_t f = 0; f < frames.size(); ++f)
    summary["frames"].push_back({{"name", frames[f].name}, {"group", fem::expression_group(frames[f].name)},
                                 {"weights", frames[f].weights}, {"used", static_cast<bool>(frame_used[f])},
                                 {"reference_start", reference.stats[f].start},
                                 {"reference_newton_iterations", reference.stats[f].newton_iterations}});
  summary["frames_used"] = used;
  summary["face_regions"] = fem::face_region_names();
  summary["face_vertices"] = [&] {
    long long n = 0;
    for (Eigen::Index v = 0; v < regions.skin.size(); ++v) {
      const std::string& r = fem::face_region_names()[static_cast<std::size_t>(regions.skin(v))];
      n += r != "neck" && r != "scalp";
    }
    return n;
  }();
  summary["notes"] = notes;
  summary["points"] = tables.rows;
  Json pf = Json::array(), conv = Json::array();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (pareto[i]) pf.push_back({{"label", points[i].label}, {"ms_per_frame", cost[i]}, {"face_mean_mm", error[i]},
                                 {"face_p95_mm", errors[i].face.p95}});
  for (const auto& c : convergence)
    conv.push_back({{"coarse", c.coarse}, {"fine", c.fine}, {"face", c.face.json()}});
  summary["pareto_front"] = pf;
  summary["convergence"] = conv;
  std::string time_step_md, time_step_title;
  if (time_steps) {
    const std::string change = time_steps->take.empty() ? time_steps->target + " over " +
                                                              fem::format_number(1e3 * time_steps->ramp) + " ms"
                                                        : "the take " + time_steps->take_name;
    time_step_title = "Time steps for sequences: " + change + " at L" +
                      std::to_string(time_steps->level) + "-K" + std::to_string(time_steps->layers) + " against " +
                      time_steps->reference_scheme + " with " + std::to_string(time_steps->reference_substeps) +
                      " substeps, " + std::to_string(size) + " rank(s)";
    Json model_options;
    const fem::TimeStepTables ts = run_time_step_study(*time_steps, a.cache, size, lhm::ModelOptions{a.mouth_cut}, model_options);
    summary["sequence"] = {{"design", time_steps->to_json()}, {"model_options", model_options}, {"rows", ts.rows}};
    time_step_md = ts.markdown;
    if (rank == 0) std::ofstream(staged->path("time_steps.csv")) << ts.csv;
  } else {
    summary["sequence"] = "off (--sequence off)";
  }
  int exit_code = used > 0 ? kExitOk : kExitFailure;
  if (used == 0) summary["error"] = "the reference is not valid on any frame: nothing to compare";
  if (rank == 0) {
    std::ofstream(staged->path("accuracy.csv")) << tables.csv;
    std::ofstream(staged->path("accuracy.md")) << tables.markdown << (time_step_md.empty() ? "" : "\n" + time_step_md);
    const std::string why = plot_accuracy(staged->staging(), "accuracy", title);
    summary["png"] = why.empty() ? Json("accuracy.png") : Json(nullptr);
    if (!why.empty()) summary["png_skipped"] = why;
    if (time_steps) {
      const std::string ts_why = plot_accuracy(staged->staging(), "time_steps", time_step_title);
      summary["sequence"]["png"] = ts_why.empty() ? Json("time_steps.png") : Json(nullptr);
      if (!ts_why.empty()) summary["sequence"]["png_skipped"] = ts_why;
    }
    summary["wall_seconds"] = total.seconds();
    write_json_atomic(staged->path("summary.json"), summary);
    std::printf("%s%s", tables.markdown.c_str(), time_step_md.empty() ? "" : ("\n" + time_step_md).c_str());
    staged->commit();
  }
  log::info("study accuracy: %zu points, %d/%zu frames used, %.0f s (%s)", points.size(), used, frames.size(),
            total.seconds(), a.out.c_str());
  return exit_code;
}

const std::vector<Study>& studies() {
  static const std::vector<Study> list = {
      {"stability", "hard cases of the head FEM (fem/stability.hpp): status, Newton its, cutbacks, min det F, time",
       [](CLI::App* s) {
         StabilityArgs& a = stability_args();
         s->add_option("--out", a.out, "output folder (summary.json, table.md)")->required();
         s->add_option("--level", a.level, "template wrap level, " + fem::scene_parameter("head", "level").range_text())
             ->capture_default_str();
         s->add_option("--layers", a.layers,
                       "tet layers per tissue, " + fem::scene_parameter("head", "layers").range_text())
             ->capture_default_str();
         s->add_option("--cache", a.cache, "folder for the template's model.h5 and activation.h5 (reused when fresh)");
         s->add_flag("--quick", a.quick, "only the quick set (the ctest label stability runs it at level 3)");
         s->add_flag("--mouth-cut", a.mouth_cut, "cut the tets along the lip line (lhm/mouth_cut.hpp; the cache keeps the closed template)");
         s->add_flag("--skins", a.skins, "write each case's output skin as DIR/skins/CASE.obj");
         s->add_option("--cases", a.cases, "only these cases of the set, comma-separated (docs/stability.md)");
         s->allow_extras();
       },
       run_stability},
      {"accuracy", "skin error against the finest FEM vs ms per frame: resolutions, tolerances, solvers, detail layer, rig, networks",
       [](CLI::App* s) {
         AccuracyArgs& a = accuracy_args();
         s->add_option("--out", a.out, "output folder (summary.json, accuracy.csv, accuracy.md, accuracy.png)")->required();
         s->add_option("--reference", a.reference, "LEVEL:LAYERS of the reference FEM (the finest)")->capture_default_str();
         s->add_option("--reference-tolerance", a.reference_tolerance, "the reference's SNES/KSP tolerance, [1e-12, 1e-1]")
             ->capture_default_str();
         s->add_option("--resolutions", a.resolutions, "comma-separated LEVEL:LAYERS at the default tolerance and solver")
             ->capture_default_str();
         s->add_option("--base", a.base, "LEVEL:LAYERS of the tolerance and solver variants")->capture_default_str();
         s->add_option("--tolerances", a.tolerances, "comma-separated SNES rtol = KSP rtol (atol 1e-2 of it) at --base")
             ->capture_default_str();
         s->add_option("--solvers", a.solvers, "comma-separated linear solver presets at --base besides auto")
             ->capture_default_str();
         s->add_option("--frames", a.frames, "frames of the expression set (fem/expression_set.hpp), or all")
             ->capture_default_str();
         s->add_option("--model", a.models, "a softdeca train folder (or model.sdm) of the template topology; repeatable");
         s->add_option("--cache", a.cache, "folder for each resolution's template and activation (CACHE/L4-K2/...)");
         s->add_flag("--mouth-cut", a.mouth_cut, "cut the tets along the lip line in every FEM setting (lhm/mouth_cut.hpp)");
         s->add_option("--live-link", a.live_link, "Live Link Face CSV for the live_link frame")->capture_default_str();
         s->add_option("--sequence", a.sequence, "LEVEL:LAYERS of the time-step study (effect inertia), or off")
             ->capture_default_str();
         s->add_option("--sequence-target", a.sequence_target, "the expression held from t = 0+ (weights)")
             ->capture_default_str();
         s->add_option("--sequence-frames", a.sequence_frames, "output frames compared, [1, 1000]")->capture_default_str();
         s->add_option("--sequence-interval", a.sequence_interval, "seconds between output frames, (0, 1]")
             ->capture_default_str();
         s->add_option("--sequence-damping", a.sequence_damping, "mass-proportional damping (1/s), [0, 1e4]")
             ->capture_default_str();
         s->add_option("--sequence-ramp", a.sequence_ramp, "seconds from neutral to the target, linear, [0, 10] (0: a step)")
             ->capture_default_str();
         s->add_option("--sequence-take", a.sequence_take,
                       "a Live Link Face CSV whose frames drive the sequence instead of --sequence-target/--sequence-ramp");
         s->add_option("--sequence-take-start", a.sequence_take_start, "first data row of --sequence-take used (t = 0)")
             ->capture_default_str();
         s->add_option("--sequence-take-fps", a.sequence_take_fps, "frames per second of --sequence-take (0: measured from its timecodes)")
             ->capture_default_str();
         s->add_option("--missing-shapes", a.missing_shapes,
                       "a take (--live-link, --sequence-take) without a column for one of the 52 shapes: error, or zero (held at 0)")
             ->capture_default_str();
         s->add_option("--sequence-stiffness-damping", a.sequence_stiffness_damping,
                       "stiffness-proportional damping beta (s), [0, 10], every run")
             ->capture_default_str();
         s->add_option("--sequence-schemes", a.sequence_schemes, "comma-separated time schemes")->capture_default_str();
         s->add_option("--sequence-substeps", a.sequence_substeps, "comma-separated time steps per output frame")
             ->capture_default_str();
         s->add_option("--sequence-reference", a.sequence_reference, "SCHEME:SUBSTEPS of the reference integration")
             ->capture_default_str();
         s->add_flag("--quick", a.quick, "the CI set: L2-K1 and L3-K1 against L4-K1 at 1e-9, two frames; time steps at L2-K1, 4 frames");
         s->allow_extras();
       },
       run_accuracy},
  };
  return list;
}

}  // namespace

void register_study(Registrar& r) {
  static CLI::App* study = nullptr;
  study = r.add("study", "studies of the head FEM (minutes to hours): study KIND --out DIR; extra -options go to PETSc",
                [] {
                  for (const Study& s : studies()) {
                    CLI::App* sub = study->get_subcommand(s.name);
                    if (sub->parsed()) return s.run(sub);
                  }
                  return static_cast<int>(kExitBadInput);
                });
  study->require_subcommand(1);
  for (const Study& s : studies()) s.options(study->add_subcommand(s.name, s.help));
}

}  // namespace softdeca::cli
