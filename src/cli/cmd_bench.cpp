// softdeca bench KIND --out DIR ...: benchmarks that write DIR/summary.json and DIR/table.md,
// with progress and ETA. Each kind is one entry of benches() below (name, help, options, run), so
// `bench effects` is one more entry. "One core": one rank, and OpenBLAS at one thread whatever the
// environment says (use_one_blas_thread(); summary.json blas_threads).
//   solve  head solve time per expression (the fixed set of bench_expressions() below) at a
//          template resolution, one core, for each solver configuration START:PRESET given to
//          --configs (default: the new default "shapes:auto" and the previous default
//          "rest:cg-gamg"), in the same run: median wall seconds and Newton iterations.
//          The block problem (plain mesh) is jobs/bench-block.sh (softdeca simulate, 1 and 2 ranks).
//   effects  one expression with the default effects only (elasticity, muscles, jaw), with each
//          optional effect added alone (settings below), and with all of them: build seconds,
//          median solve seconds and Newton iterations, each relative to the baseline. Cases with
//          inertia solve a short sequence instead (static neutral, then the expression switched
//          on for kInertiaSteps time steps): their figures are per time step. Effect contact
//          needs the mouth cut and a lip frame (--lip-weights): its case runs on the cut
//          template, against the cut template's own baseline "mouth-cut" (default effects), once
//          between the lips and once with the teeth too ([contact] teeth); the eyelids
//          ([contact] eyelids) on an eye frame (--eye-weights) against "mouth-cut-eyes".
#include <dlfcn.h>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/log.hpp"
#include "core/rank0.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "fem/activation.hpp"
#include "fem/contact.hpp"
#include "fem/expression_set.hpp"
#include "fem/head_solver.hpp"
#include "fem/material.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/parameters.hpp"
#include "fem/petsc_session.hpp"
#include "fem/petsc_util.hpp"
#include "fem/template_cache.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::cli {
namespace {

/// One bench kind: registers its options on its sub-subcommand, runs after parsing.
struct Bench {
  const char* name;
  const char* help;
  std::function<void(CLI::App*)> options;
  std::function<int(CLI::App*)> run;
};

/// The benches time one core: OpenBLAS (PETSc's BLAS, MUMPS, CHOLMOD) at one thread, whatever
/// OPENBLAS_NUM_THREADS says. OpenBLAS reads that variable once, when it is loaded (before main),
/// so setting it here would be too late: openblas_set_num_threads() resizes its pool at run time.
/// Looked up in the loaded libraries (another BLAS has no such call). Returns the BLAS threads
/// now in use (openblas_get_num_threads()), -1 where the BLAS is not OpenBLAS (summary.json's
/// blas_threads; null there).
int use_one_blas_thread() {
  using SetThreads = void (*)(int);
  using GetThreads = int (*)();
  auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (!set || !get) return -1;
  set(1);
  return get();
}

int& blas_threads() {
  static int n = -1;
  return n;
}

Json blas_threads_json() { return blas_threads() > 0 ? Json(blas_threads()) : Json(nullptr); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---- bench solve --------------------------------------------------------------------------

struct SolveArgs {
  std::string out, cache, configs = "shapes:auto,rest:cg-gamg", material = fem::MaterialParams{}.model;
  int level = 4, layers = 2, repeat = 1, expressions = 20;
  std::string only;  // comma-separated expression names (empty: all)
  std::string live_link = fem::default_live_link_take();
  std::string missing_shapes = "error";  // --live-link without a column for one of the 52 shapes: error or zero
  bool mouth_cut = false;  // lhm::ModelOptions::mouth_cut
};
SolveArgs& solve_args() {
  static SolveArgs a;
  return a;
}

using Expression = fem::NamedExpression;

/// The documented set of fem/expression_set.hpp; its notes (the Live Link frame) into `notes`.
std::vector<Expression> bench_expressions(const std::string& csv, Json& notes, const std::string& missing_shapes = "error") {
  std::vector<std::string> lines;
  std::vector<Expression> out = fem::expression_set(csv, lines, missing_shapes, "--missing-shapes");
  for (const std::string& l : lines) notes.push_back(l);
  return out;
}

/// The expressions of `all` named in `names` (comma-separated), in the set's order; InputError
/// (--only) for a name that is not in the set.
std::vector<Expression> only_expressions(const std::vector<Expression>& all, const std::string& names) {
  std::vector<std::string> wanted;
  std::stringstream ss(names);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const bool known = std::any_of(all.begin(), all.end(), [&](const Expression& e) { return e.name == name; });
    if (!known) throw InputError("", "--only", "no expression '" + name + "' in the set");
    wanted.push_back(name);
  }
  std::vector<Expression> out;
  for (const Expression& e : all)
    if (std::find(wanted.begin(), wanted.end(), e.name) != wanted.end()) out.push_back(e);
  return out;
}

/// A solver configuration "START:PRESET[:RTOL][:fresh][+NAME=VALUE...]", e.g. "shapes:auto",
/// "shapes:auto:1e-5" or "shapes:auto+mg_levels_ksp_max_it=2" (START: shapes | rest; RTOL: the
/// Newton tolerance SolveControls::rtol, default the head frames' fem::head_frame_controls().rtol;
/// ":fresh": a new SNES and preconditioner for every warm solve, SolveControls::keep_warm_solver =
/// false, the behaviour before it was kept; "+NAME=VALUE": the PETSc option -NAME VALUE set for
/// this configuration's solves only, "+NAME" a flag, so that a former default sits beside the
/// new one in one run; the kept warm SNES is per configuration, NonlinearSolver).
struct Config {
  std::string name;
  fem::SolveControls controls;
  std::vector<std::pair<std::string, std::string>> options;  // ("-NAME", VALUE)
};

/// Sets PETSc options for its lifetime and restores what was there before (a user's value, a
/// project default, or nothing).
class ScopedPetscOptions {
 public:
  explicit ScopedPetscOptions(const std::vector<std::pair<std::string, std::string>>& options) {
    for (const auto& [name, value] : options) {
      char old[256] = "";
      PetscBool set = PETSC_FALSE;
      SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, name.c_str(), old, sizeof old, &set));
      previous_.emplace_back(name, set ? std::optional<std::string>(old) : std::nullopt);
      SOFTDECA_PETSC(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
    }
  }
  ~ScopedPetscOptions() {
    for (auto it = previous_.rbegin(); it != previous_.rend(); ++it) {
      if (it->second) PetscOptionsSetValue(nullptr, it->first.c_str(), it->second->empty() ? nullptr : it->second->c_str());
      else PetscOptionsClearValue(nullptr, it->first.c_str());
    }
  }
  ScopedPetscOptions(const ScopedPetscOptions&) = delete;
  ScopedPetscOptions& operator=(const ScopedPetscOptions&) = delete;

 private:
  std::vector<std::pair<std::string, std::optional<std::string>>> previous_;
};

std::vector<Config> parse_configs(const std::string& text) {
  std::vector<Config> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::vector<std::pair<std::string, std::string>> options;
    if (const auto plus = item.find('+'); plus != std::string::npos) {
      std::stringstream os(item.substr(plus + 1));
      std::string option;
      while (std::getline(os, option, '+')) {
        const auto eq = option.find('=');
        const std::string name = option.substr(0, eq);
        if (name.empty() || name[0] == '-')
          throw InputError("", "--configs", "expected +NAME=VALUE (NAME without its '-'), got '+" + option + "' in '" + item + "'");
        options.emplace_back("-" + name, eq == std::string::npos ? std::string() : option.substr(eq + 1));
      }
    }
    const std::string name = item;
    item = item.substr(0, item.find('+'));
    const auto colon = item.find(':');
    if (colon == std::string::npos) throw InputError("", "--configs", "expected START:PRESET, got '" + item + "'");
    Config c{name, fem::head_frame_controls(), options};
    const std::string start = item.substr(0, colon);
    std::string preset = item.substr(colon + 1);
    if (preset.size() > 6 && preset.compare(preset.size() - 6, 6, ":fresh") == 0) {
      preset.resize(preset.size() - 6);
      c.controls.keep_warm_solver = false;
    }
    if (const auto second = preset.find(':'); second != std::string::npos) {
      const std::string rtol = preset.substr(second + 1);
      preset.resize(second);
      char* end = nullptr;
      c.controls.rtol = std::strtod(rtol.c_str(), &end);
      if (rtol.empty() || *end != '\0' || !(c.controls.rtol > 0.0 && c.controls.rtol < 1.0))
        throw InputError("", "--configs", "RTOL must be a number in (0, 1), got '" + rtol + "' in '" + item + "'");
    }
    if (start == "shapes") c.controls.start = fem::SolveStart::kShapes;
    else if (start == "rest") c.controls.start = fem::SolveStart::kRest;
    else throw InputError("", "--configs", "START must be shapes or rest, got '" + start + "'");
    fem::check_linear_solver_name(preset, "", "--configs");
    c.controls.linear_solver = preset;
    out.push_back(c);
  }
  if (out.empty()) throw InputError("", "--configs", "expected at least one START:PRESET");
  return out;
}

/// The template at the bench's resolution (fem/template_cache.hpp).
lhm::HeadModel bench_head(const SolveArgs& a, Json* applied = nullptr) {
  lhm::ModelOptions options;
  options.mouth_cut = a.mouth_cut;
  return fem::cached_template(a.level, a.layers, a.cache, "bench", options, applied);
}

/// Where a sample's wall seconds went: its phases (HeadSolver::solve) and, inside the nonlinear
/// solves, PETSc's events between `before` and `after` (fem::solver_event_seconds; the SNES
/// figures include the failed tries and the partial start's continuation). "snes_other" is
/// SNESSolve less its Jacobians, line searches, KSP solves and PC set-ups; "outside_snes" the
/// sample less SNESSolve (effects, start, admissibility tests, predictors, skins).
Json solve_breakdown(const fem::SampleResult& r, const std::map<std::string, double>& before,
                     const std::map<std::string, double>& after) {
  auto d = [&](const char* event) { return after.at(event) - before.at(event); };
  const fem::SamplePhaseSeconds& p = r.phase_seconds;
  const double sample = p.effects + p.start + p.solve + p.skin;
  return {{"effects_setup", p.effects},
          {"warm_start", p.start},
          {"solves", p.solve},
          {"skin", p.skin},
          {"snes", d("SNESSolve")},
          {"jacobian", d("SNESJacobianEval")},
          {"line_search", d("SNESLineSearch")},
          {"ksp_solve", d("KSPSolve")},
          {"pc_setup", d("PCSetUp")},
          {"pc_setup_ptap", d("MatPtAPSymbolic") + d("MatPtAPNumeric")},
          {"pc_setup_coarsen", d("MatCoarsen")},
          {"function_evaluations", d("SNESFunctionEval")},
          {"objective_evaluations", d("SNESObjectiveEval")},
          {"snes_other", d("SNESSolve") - d("SNESJacobianEval") - d("SNESLineSearch") - d("KSPSolve") - d("PCSetUp")},
          {"outside_snes", sample - d("SNESSolve")}};
}

int run_solve(CLI::App* sub) {
  const SolveArgs& a = solve_args();
  check_option(fem::scene_parameter("head", "level"), a.level, "--level");
  check_option(fem::scene_parameter("head", "layers"), a.layers, "--layers");
  if (a.repeat < 1 || a.repeat > 100) throw InputError("", "--repeat", "got " + std::to_string(a.repeat) + ", expected 1..100");
  if (a.expressions < 1) throw InputError("", "--expressions", "expected >= 1");
  const std::vector<Config> configs = parse_configs(a.configs);
  fem::MaterialParams material;
  material.model = a.material;
  fem::validate_material_params(material, "", "--material");
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size != 1) throw InputError("", "bench solve", "runs on one core: start it without mpirun (got " + std::to_string(size) + " ranks)");
  fem::PetscSession petsc(sub->remaining());
  std::optional<StagedOutput> staged;
  staged.emplace(a.out);  // bad --out: exit 2 before any work
  Timer total;
  Json notes = Json::array();
  std::vector<Expression> exprs = bench_expressions(a.live_link, notes, a.missing_shapes);
  if (static_cast<int>(exprs.size()) > a.expressions) exprs.resize(static_cast<std::size_t>(a.expressions));
  if (!a.only.empty()) exprs = only_expressions(exprs, a.only);

  // Warm cache: the template and its activation (with the node extensions) before any timing.
  Timer setup;
  Json model_options;
  const lhm::HeadModel model = bench_head(a, &model_options);
  fem::HeadSolver solver(model, {"elasticity", "muscles", "jaw"}, PETSC_COMM_SELF, "bench solve");
  const double setup_seconds = setup.seconds();
  fem::HeadMaterials materials;
  materials.fat.model = materials.muscle.model = a.material;
  const int tets = model.tets.mesh.num_tets(), dofs = 3 * model.tets.mesh.num_nodes();
  log::info("bench solve: %zu expressions x %zu configs x %d repeats, level %d, %d layers, %d tets, %d DOFs; set-up %.1f s",
            exprs.size(), configs.size(), a.repeat, a.level, a.layers, tets, dofs, setup_seconds);

  // results[c][e]: per configuration and expression.
  struct Run {
    std::vector<double> seconds;
    fem::SolveStats stats;  // of the last repeat
    double rig_share = 0.0, rig_share_without_detail = 0.0;
    double cpu_seconds = 0.0;                // process CPU seconds of the last repeat
    RowMatX3d skin;                          // of the last repeat
    double max_skin_change_vs_first = 0.0;   // mm, against the first configuration's skin
    Json breakdown;                          // of the last repeat: where its seconds went
  };
  std::vector<std::vector<Run>> results(configs.size(), std::vector<Run>(exprs.size()));
  const std::size_t jobs = exprs.size() * configs.size() * static_cast<std::size_t>(a.repeat);
  std::size_t done = 0;
  Timer solving;
  fem::solver_event_seconds();  // starts PETSc's logging (the breakdown's SNES/KSP/PC figures)
  // Expression-major, configurations interleaved: both see the same machine load.
  for (std::size_t e = 0; e < exprs.size(); ++e)
    for (int k = 0; k < a.repeat; ++k)
      for (std::size_t c = 0; c < configs.size(); ++c) {
        Timer t;
        const std::clock_t cpu0 = std::clock();  // process CPU time: comparable on a shared machine
        const std::map<std::string, double> events0 = fem::solver_event_seconds();
        std::optional<ScopedPetscOptions> scoped;
        scoped.emplace(configs[c].options);
        const fem::SampleResult r = solver.solve(materials, exprs[e].w, configs[c].controls);
        scoped.reset();
        Run& run = results[c][e];
        run.seconds.push_back(t.seconds());
        run.cpu_seconds = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
        run.breakdown = solve_breakdown(r, events0, fem::solver_event_seconds());
        run.stats = r.stats;
        run.rig_share = fem::rig_share(model.skin.V, r.skin, r.linear);
        run.rig_share_without_detail = fem::rig_share(model.skin.V, r.embedded, r.linear);
        run.skin = r.skin;
        if (c > 0 && results[0][e].skin.rows() == r.skin.rows())
          run.max_skin_change_vs_first = (r.skin - results[0][e].skin).rowwise().norm().maxCoeff();
        ++done;
        const double eta = solving.seconds() / static_cast<double>(done) * static_cast<double>(jobs - done);
        log::info("[%zu/%zu] %-18s %-20s %5.2f s, %2d Newton (%s)%s; ETA %.0f s", done, jobs, exprs[e].name.c_str(),
                  configs[c].name.c_str(), run.seconds.back(), r.stats.newton_iterations, r.stats.start.c_str(),
                  r.stats.valid ? "" : " INVALID", eta);
      }

  Json summary;
  summary["bench"] = "solve";
  summary["level"] = a.level;
  summary["layers"] = a.layers;
  summary["mouth_cut"] = model_options.contains("mouth_cut") ? model_options["mouth_cut"] : Json(false);
  summary["tets"] = tets;
  summary["dofs"] = dofs;
  summary["material"] = a.material;
  summary["repeat"] = a.repeat;
  summary["ranks"] = 1;
  summary["blas_threads"] = blas_threads_json();
  summary["setup_seconds"] = setup_seconds;
  summary["notes"] = notes;
  Json cfg_json = Json::array(), expr_json = Json::array();
  std::vector<double> medians;
  for (std::size_t c = 0; c < configs.size(); ++c) {
    std::vector<double> secs, its, cpu;
    int valid = 0, warm = 0;
    for (const Run& r : results[c]) {
      secs.push_back(median(r.seconds));
      cpu.push_back(r.cpu_seconds);
      its.push_back(r.stats.newton_iterations);
      valid += r.stats.valid;
      warm += r.stats.start == "warm";
    }
    medians.push_back(median(secs));
    Json breakdown = Json::object();  // per component: the median over the expressions
    for (const auto& item : results[c].front().breakdown.items()) {
      std::vector<double> v;
      for (const Run& r : results[c]) v.push_back(r.breakdown[item.key()].get<double>());
      breakdown[item.key()] = median(v);
    }
    Json options = Json::object();
    for (const auto& [name, value] : configs[c].options) options[name] = value;
    cfg_json.push_back({{"config", configs[c].name},
                        {"petsc_options", options},
                        {"median_breakdown_seconds", breakdown},
                        {"start", fem::solve_start_name(configs[c].controls.start)},
                        {"linear_solver", configs[c].controls.linear_solver},
                        {"rtol", configs[c].controls.rtol},
                        {"keep_warm_solver", configs[c].controls.keep_warm_solver},
                        {"median_seconds", median(secs)},
                        {"median_newton_iterations", median(its)},
                        {"median_cpu_seconds", median(cpu)},
                        {"total_seconds", [&] { double s = 0; for (double x : secs) s += x; return s; }()},
                        {"valid", valid},
                        {"warm_starts", warm}});
  }
  for (std::size_t e = 0; e < exprs.size(); ++e) {
    Json j{{"name", exprs[e].name}, {"weights", exprs[e].weights}};
    Json per = Json::object();
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const Run& r = results[c][e];
      per[configs[c].name] = {{"median_seconds", median(r.seconds)},
                              {"seconds", r.seconds},
                              {"newton_iterations", r.stats.newton_iterations},
                              // of the last repeat: inside the nonlinear solves (their assembly and
                              // linear solves) and the rest of the sample (start, effects, skins)
                              {"cpu_seconds", r.cpu_seconds},
                              {"solver_seconds", r.stats.seconds},
                              {"assembly_seconds", r.stats.assembly_seconds},
                              {"linear_solve_seconds", r.stats.linear_solve_seconds},
                              {"outside_solver_seconds", r.seconds.back() - r.stats.seconds},
                              {"breakdown_seconds", r.breakdown},
                              {"max_skin_change_vs_first_config_mm", r.max_skin_change_vs_first},
                              {"start", r.stats.start},
                              {"start_note", r.stats.start_note},
                              {"valid", r.stats.valid},
                              {"converged", r.stats.converged},
                              {"inverted_tets", r.stats.inverted_tets},
                              {"min_det_F", r.stats.min_det_F},
                              {"linear_solver", r.stats.linear_solver},
                              {"rig_share", r.rig_share},
                              {"rig_share_without_detail", r.rig_share_without_detail}};
    }
    j["configs"] = per;
    expr_json.push_back(j);
  }
  summary["configs"] = cfg_json;
  summary["expressions"] = expr_json;
  if (configs.size() >= 2 && medians[0] > 0.0) summary["median_ratio_last_over_first"] = medians.back() / medians[0];
  summary["wall_seconds"] = total.seconds();

  // table.md: one row per expression, the configurations side by side.
  std::string t = "# bench solve: template level " + std::to_string(a.level) + ", " + std::to_string(a.layers) +
                  " layer(s), " + std::to_string(tets) + " tets, " + a.material + ", one core, median of " +
                  std::to_string(a.repeat) + "\n\n| expression |";
  for (std::size_t c = 0; c < configs.size(); ++c)
    t += " " + configs[c].name + " s | its | start |" + (c > 0 ? " skin vs first mm |" : "");
  t += "\n|---|";
  for (std::size_t c = 0; c < configs.size(); ++c) t += c > 0 ? "---|---|---|---|" : "---|---|---|";
  t += "\n";
  for (std::size_t e = 0; e < exprs.size(); ++e) {
    t += "| " + exprs[e].name + " |";
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const Run& r = results[c][e];
      t += " " + format_value("%.2f", median(r.seconds)) + " | " + std::to_string(r.stats.newton_iterations) + " | " +
           r.stats.start + (r.stats.valid ? "" : " (invalid)") + " |";
      if (c > 0) t += " " + format_value("%.1e", r.max_skin_change_vs_first) + " |";
    }
    t += "\n";
  }
  t += "| **median** |";
  for (std::size_t c = 0; c < configs.size(); ++c)
    t += " **" + format_value("%.2f", medians[c]) + "** | " + format_value("%.0f", cfg_json[c]["median_newton_iterations"].get<double>()) +
         (c > 0 ? " | | |" : " | |");
  t += "\n";
  for (const auto& n : notes) t += "\n" + n.get<std::string>() + "\n";
  std::printf("%s", t.c_str());
  write_json_atomic(staged->path("summary.json"), summary);
  std::ofstream(staged->path("table.md")) << t;
  staged->commit();
  log::info("bench solve: %.0f s in all (%s)", total.seconds(), a.out.c_str());
  return kExitOk;
}

// ---- bench effects ------------------------------------------------------------------------

struct EffectsArgs {
  std::string out, cache, weights = "mouthSmileLeft=1, mouthSmileRight=1, jawOpen=0.3";
  std::string lip_weights = "mouthClose=1";  // the frame of the mouth-cut cases (contact)
  std::string eye_weights = "eyeBlinkLeft=1, eyeBlinkRight=1, eyeSquintLeft=1, eyeSquintRight=1";  // eyelid cases
  int level = 4, layers = 2, repeat = 3;
};
EffectsArgs& effects_args() {
  static EffectsArgs a;
  return a;
}

/// One case of bench effects: the effect list and the settings that make each optional effect
/// do something (gravity lying on the back, the left side paralysed, 30 % more fat, stiffer
/// cheeks with stronger lips).
struct EffectsCase {
  std::string name;
  std::vector<std::string> effects;
  bool mouth_cut = false;  // on the cut template with --lip-weights, against its own baseline
  std::size_t baseline = 0;  // the row it is compared with
  bool teeth = false;  // [contact] teeth
  bool eyes = false;   // the frame --eye-weights (the eyelid cases, on the cut template)
  bool eyelids = false;  // [contact] eyelids
  bool sequence() const { return std::find(effects.begin(), effects.end(), "inertia") != effects.end(); }
};
constexpr int kInertiaSteps = 4;  // time steps of a case with inertia (h: effects_materials)
std::vector<EffectsCase> effects_cases() {
  const std::vector<std::string> base = {"elasticity", "muscles", "jaw"};
  std::vector<EffectsCase> cases = {{"baseline", base}};
  std::vector<std::string> all = base;
  for (const char* e : {"gravity", "paralysis", "weight-change", "local-materials", "inertia"}) {
    std::vector<std::string> with = base;
    with.emplace_back(e);
    cases.push_back({e, with});
    all.emplace_back(e);
  }
  cases.push_back({"all", all});  // every effect but contact (which needs the cut template)
  const std::size_t cut = cases.size();
  cases.push_back({"mouth-cut", base, true, cut});
  std::vector<std::string> contact = base;
  contact.emplace_back("contact");
  cases.push_back({"contact", contact, true, cut});
  cases.push_back({"contact-teeth", contact, true, cut, true});
  const std::size_t eyes = cases.size();
  cases.push_back({"mouth-cut-eyes", base, true, eyes, false, true});
  cases.push_back({"contact-eyelids", contact, true, eyes, false, true, true});
  return cases;
}
fem::HeadMaterials effects_materials() {
  fem::HeadMaterials m;
  m.gravity.acceleration = {0.0, 0.0, -9810.0};
  m.paralysis.side = "left";
  m.paralysis.level = 1.0;
  m.weight_change.fat_volume_factor = 1.3;
  m.local_materials.youngs_factor = {{"cheek_left", 3.0}, {"cheek_right", 3.0}};
  m.local_materials.strength_factor = {{"lips", 2.0}};
  m.inertia.scheme = "bdf2";
  m.inertia.damping = 40.0;
  m.inertia.time_step = 0.005;  // s (100 fps, 2 substeps; inputs/scenes/dynamics.toml now steps 2.5 ms)
  return m;
}

/// A case with inertia: restart, a static solve of the neutral face (the initial state, not
/// timed), then kInertiaSteps time steps with the expression `w` switched on, each from the last.
/// The last step's result with its Newton iterations per step, and the seconds per step.
struct InertiaRun {
  fem::SampleResult last;
  double seconds_per_step = 0.0;
};
InertiaRun inertia_steps(fem::HeadSolver& solver, const fem::HeadMaterials& materials, const std::array<double, 52>& w) {
  solver.restart_sequence();
  fem::SolveControls controls = fem::head_frame_controls();  // as softdeca simulate's sequence frames
  controls.start = fem::SolveStart::kPrevious;
  solver.solve(materials, std::array<double, 52>{}, controls);
  InertiaRun run;
  int newton = 0;
  Timer t;
  for (int k = 0; k < kInertiaSteps; ++k) {
    const RowMatX3d previous = solver.node_positions();
    run.last = solver.solve(materials, w, controls, &previous);
    newton += run.last.stats.newton_iterations;
  }
  run.seconds_per_step = t.seconds() / kInertiaSteps;
  run.last.stats.newton_iterations = (newton + kInertiaSteps / 2) / kInertiaSteps;
  return run;
}

int run_effects(CLI::App*) {
  const EffectsArgs& a = effects_args();
  SolveArgs head;
  head.level = a.level;
  head.layers = a.layers;
  head.cache = a.cache;
  check_option(fem::scene_parameter("head", "level"), a.level, "--level");
  check_option(fem::scene_parameter("head", "layers"), a.layers, "--layers");
  if (a.repeat < 1 || a.repeat > 100) throw InputError("", "--repeat", "got " + std::to_string(a.repeat) + ", expected 1..100");
  const std::array<double, 52> w = lhm::parse_weights(a.weights, "--weights");
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size != 1) throw InputError("", "bench effects", "runs on one core: start it without mpirun (got " + std::to_string(size) + " ranks)");
  std::optional<StagedOutput> staged;
  staged.emplace(a.out);  // bad --out: exit 2 before any work
  Timer total;
  const std::array<double, 52> lip_w = lhm::parse_weights(a.lip_weights, "--lip-weights");
  const lhm::HeadModel model = bench_head(head);
  // The cut template: the same build with the mouth cut applied (not a second template build);
  // each simulator's activation cache is its template's file (fem/template_cache.cpp).
  lhm::HeadModel cut_model = model;
  lhm::ModelOptions cut_options;
  cut_options.mouth_cut = true;
  lhm::apply_model_options(cut_model, cut_options);
  auto activation_cache = [&](bool mouth_cut) {
    return a.cache.empty() ? std::filesystem::path()
                           : std::filesystem::path(a.cache) / (mouth_cut ? "activation-mouth-cut.h5" : "activation.h5");
  };
  const fem::HeadMaterials materials = effects_materials();
  fem::HeadMaterials teeth_materials = materials, eyelid_materials = materials;
  teeth_materials.contact.teeth = true;
  eyelid_materials.contact.eyelids = true;
  const std::array<double, 52> eye_w = lhm::parse_weights(a.eye_weights, "--eye-weights");
  const std::vector<EffectsCase> cases = effects_cases();
  Json rows = Json::array();
  std::string table = "# bench effects: template level " + std::to_string(a.level) + ", " + std::to_string(a.layers) +
                      " layer(s), " + std::to_string(model.tets.mesh.num_tets()) + " tets, weights \"" + a.weights +
                      "\", one core, median of " + std::to_string(a.repeat) +
                      "\n\n| effects | build s | solve s | x baseline | Newton its | valid | max skin change vs baseline mm |\n"
                      "|---|---|---|---|---|---|---|\n";
  // Every case's simulator first (build times), then the solves interleaved case by case in each
  // repeat, after one discarded warm-up solve, so that all cases see the same machine load.
  std::vector<std::unique_ptr<fem::HeadSolver>> solvers;
  std::vector<double> build_seconds;
  for (const EffectsCase& k : cases) {
    Timer build;
    fem::set_activation_cache_file(activation_cache(k.mouth_cut));
    solvers.push_back(
        std::make_unique<fem::HeadSolver>(k.mouth_cut ? cut_model : model, k.effects, PETSC_COMM_SELF, "bench effects"));
    build_seconds.push_back(build.seconds());
  }
  // The head frames' solver settings of `softdeca simulate` (rtol fem::kHeadFrameRtol), not
  // SolveControls{} (the mesh scenes' 1e-8): the figures are what a scene's frame costs.
  const fem::SolveControls frame_controls = fem::head_frame_controls();
  solvers[0]->solve(materials, w, frame_controls);  // warm-up (first solve of the process), not timed
  std::vector<std::vector<double>> secs(cases.size());
  std::vector<fem::SampleResult> last(cases.size());
  for (int i = 0; i < a.repeat; ++i)
    for (std::size_t c = 0; c < cases.size(); ++c) {
      if (cases[c].sequence()) {  // seconds and Newton iterations per time step
        const InertiaRun run = inertia_steps(*solvers[c], materials, w);
        last[c] = run.last;
        secs[c].push_back(run.seconds_per_step);
      } else {
        Timer t;
        const EffectsCase& k = cases[c];
        last[c] = solvers[c]->solve(k.teeth ? teeth_materials : k.eyelids ? eyelid_materials : materials,
                                    k.eyes ? eye_w : k.mouth_cut ? lip_w : w, frame_controls);
        secs[c].push_back(t.seconds());
      }
      const std::size_t done = i * cases.size() + c + 1, all = a.repeat * cases.size();
      log::info("[%zu/%zu] %-16s solve %.3f s, %d Newton its%s; ETA %.0f s", done, all, cases[c].name.c_str(),
                secs[c].back(), last[c].stats.newton_iterations, last[c].stats.valid ? "" : " INVALID",
                total.seconds() / done * (all - done));
    }
  const std::vector<int> lips = fem::contact::lip_faces(cut_model);
  const std::vector<int> lids = fem::contact::eyelid_faces(cut_model);
  std::string lip_notes, lid_notes;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const EffectsCase& k = cases[c];
    const fem::SampleResult& r = last[c];
    const double solve = median(secs[c]);
    const double base_solve = median(secs[k.baseline]), base_build = build_seconds[k.baseline];
    const int base_its = last[k.baseline].stats.newton_iterations;
    const double change = (r.skin - last[k.baseline].skin).rowwise().norm().maxCoeff();
    rows.push_back({{"case", k.name}, {"effects", k.effects}, {"build_seconds", build_seconds[c]},
                    {"solve_seconds_median", solve}, {"solve_seconds", secs[c]},
                    {"solve_ratio_to_baseline", base_solve > 0 ? solve / base_solve : 0.0},
                    {"build_seconds_over_baseline", build_seconds[c] - base_build},
                    {"newton_iterations", r.stats.newton_iterations},
                    {"newton_iterations_over_baseline", r.stats.newton_iterations - base_its},
                    {"start", r.stats.start}, {"valid", r.stats.valid},
                    {"time_steps", k.sequence() ? kInertiaSteps : 0},  // > 0: seconds and Newton its per step
                    {"max_skin_change_vs_baseline_mm", change}, {"effect_reports", solvers[c]->report()},
                    {"baseline", cases[k.baseline].name}, {"mouth_cut", k.mouth_cut}, {"contact_eyelids", k.eyelids}});
    // Intersecting face pairs (CGAL) of the eyelids (eye frames) or the lips (cut frames): output
    // skin, embedded skin, linear rig.
    const auto count_crossings = [&](const auto& faces, const char* field, std::string& notes) {
      const auto& F = cut_model.skin.F;
      const int skin = fem::contact::count_face_self_intersections(r.skin, F, faces);
      const int embedded = fem::contact::count_face_self_intersections(r.embedded, F, faces);
      const int linear = fem::contact::count_face_self_intersections(r.linear, F, faces);
      rows.back()[field] = {{"skin", skin}, {"embedded", embedded}, {"linear", linear}};
      notes += " " + k.name + " " + std::to_string(skin) + " / " + std::to_string(embedded) + " / " +
               std::to_string(linear) + ";";
    };
    if (k.eyes) count_crossings(lids, "eyelid_self_intersections", lid_notes);
    else if (k.mouth_cut) count_crossings(lips, "lip_self_intersections", lip_notes);
    table += "| " + k.name + " | " + format_value("%.2f", build_seconds[c]) + " | " + format_value("%.3f", solve) + " | " +
             format_value("%.2f", base_solve > 0 ? solve / base_solve : 0.0) + " | " + std::to_string(r.stats.newton_iterations) +
             " | " + (r.stats.valid ? "yes" : "no") + " | " + format_value("%.3f", change) + " |\n";
  }
  table += "\nmouth-cut and contact: the template with the mouth cut and the frame \"" + a.lip_weights +
           "\", each against mouth-cut (default effects); intersecting lip face pairs, skin / embedded / linear rig:" +
           lip_notes + "\n";
  table += "\nmouth-cut-eyes and contact-eyelids ([contact] eyelids = true): the cut template and the frame \"" +
           a.eye_weights + "\", against mouth-cut-eyes; intersecting eyelid face pairs, skin / embedded / linear rig:" +
           lid_notes + "\n";
  table += a.cache.empty() ? "\nEvery build includes computing the activation data (no --cache).\n"
                           : "\nThe first build per template includes computing (or loading) the activation data; the "
                             "others load it from the cache it wrote.\n";
  table += "\nSettings: gravity lying on the back (1 g along -Z; the effect applies g - g_ref), paralysis of the "
           "left side at level 1, weight-change fat volume x1.3, local-materials E x3 in both cheeks and muscle "
           "strength x2 in the lips, inertia bdf2 with h = 5 ms and damping 40/s: a static neutral face, then the "
           "expression switched on for " + std::to_string(kInertiaSteps) + " time steps (solve s and Newton its per "
           "step, skin change of the last step: the tissue still on its way; 'all' includes inertia). Newton rtol " +
           fem::format_number(frame_controls.rtol) + " (the head frames' default of softdeca simulate).\n";
  Json summary{{"bench", "effects"}, {"level", a.level}, {"layers", a.layers}, {"tets", model.tets.mesh.num_tets()},
               {"weights", a.weights}, {"repeat", a.repeat}, {"ranks", 1}, {"blas_threads", blas_threads_json()},
               {"rtol", frame_controls.rtol}, {"cases", rows},
               {"wall_seconds", total.seconds()}};
  std::printf("%s", table.c_str());
  write_json_atomic(staged->path("summary.json"), summary);
  std::ofstream(staged->path("table.md")) << table;
  staged->commit();
  return kExitOk;
}

/// The options every head bench has: --out, --level, --layers, --cache.
void add_head_options(CLI::App* s, std::string& out, int& level, int& layers, std::string& cache) {
  s->add_option("--out", out, "output folder (summary.json, table.md)")->required();
  s->add_option("--level", level, "template wrap level, " + fem::scene_parameter("head", "level").range_text())
      ->capture_default_str();
  s->add_option("--layers", layers, "tet layers per tissue, " + fem::scene_parameter("head", "layers").range_text())
      ->capture_default_str();
  s->add_option("--cache", cache, "folder for the template's model.h5 and activation.h5 (reused when fresh)");
}

const std::vector<Bench>& benches() {
  static const std::vector<Bench> list = {
      {"solve", "head solve time per expression (20 fixed expressions), configurations side by side, one core",
       [](CLI::App* s) {
         SolveArgs& a = solve_args();
         add_head_options(s, a.out, a.level, a.layers, a.cache);
         s->add_option("--configs", a.configs,
                       "comma-separated START:PRESET[:RTOL][:fresh][+NAME=VALUE...] (START shapes|rest; PRESET auto|cg-gamg|cg-gamg-plain|cg-gamg-ew|cg-gamg-lag|cg-gamg-once|cholmod|mumps; RTOL Newton tolerance, default the head frames' " +
                           fem::format_number(fem::head_frame_controls().rtol) +
                           "; fresh: a new SNES and preconditioner for every warm solve, not the last one's; +NAME=VALUE: PETSc option -NAME VALUE for this configuration only, +NAME a flag)")
             ->capture_default_str();
         s->add_option("--repeat", a.repeat, "solves per expression and configuration (median), 1..100")->capture_default_str();
         s->add_option("--expressions", a.expressions, "only the first N expressions of the set")->capture_default_str();
         s->add_option("--only", a.only, "only these expressions (comma-separated names of the set)");
         s->add_option("--material", a.material, "material of fat and muscle")->capture_default_str();
         s->add_option("--live-link", a.live_link, "Live Link Face CSV for the last expression")->capture_default_str();
         s->add_option("--missing-shapes", a.missing_shapes,
                       "--live-link without a column for one of the 52 shapes: error, or zero (held at 0)")
             ->capture_default_str();
         s->add_flag("--mouth-cut", a.mouth_cut, "cut the tets along the lip line (lhm/mouth_cut.hpp; the cache keeps the closed template)");
         s->allow_extras();
       },
       run_solve},
      {"effects", "one expression with each optional effect alone and all together against the default effects, one core",
       [](CLI::App* s) {
         EffectsArgs& a = effects_args();
         add_head_options(s, a.out, a.level, a.layers, a.cache);
         s->add_option("--weights", a.weights, "the expression (\"name=value, ...\")")->capture_default_str();
         s->add_option("--repeat", a.repeat, "solves per case (median), 1..100")->capture_default_str();
         s->add_option("--lip-weights", a.lip_weights, "the frame of the mouth-cut cases (contact)")->capture_default_str();
         s->add_option("--eye-weights", a.eye_weights, "the frame of the eyelid cases (mouth-cut-eyes, contact-eyelids)")
             ->capture_default_str();
       },
       run_effects},
  };
  return list;
}

}  // namespace

void register_bench(Registrar& r) {
  static CLI::App* bench = nullptr;
  bench = r.add("bench", "benchmarks (bench KIND --out DIR; summary.json, table.md); extra -options go to PETSc", [] {
    for (const Bench& b : benches()) {
      CLI::App* sub = bench->get_subcommand(b.name);
      if (!sub->parsed()) continue;
      blas_threads() = use_one_blas_thread();
      return b.run(sub);
    }
    return static_cast<int>(kExitBadInput);
  });
  bench->require_subcommand(1);
  for (const Bench& b : benches()) b.options(bench->add_subcommand(b.name, b.help));
}

}  // namespace softdeca::cli
