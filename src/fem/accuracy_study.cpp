#include "fem/accuracy_study.hpp"

#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>

#include "core/format.hpp"
#include "core/timer.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/head_solver.hpp"
#include "fem/parameters.hpp"
#include "fem/petsc_util.hpp"
#include "fem/template_cache.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {
namespace {

std::string resolution_label(int level, int layers) {
  return "L" + std::to_string(level) + "-K" + std::to_string(layers);
}

/// Sets a PETSc option for its lifetime and restores what was there before (a user's value, the
/// project default set by the first solve, or nothing).
class ScopedPetscOption {
 public:
  ScopedPetscOption(const std::string& name, const std::string& value) : name_(name) {
    char old[256];
    PetscBool set = PETSC_FALSE;
    SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, name.c_str(), old, sizeof old, &set));
    if (set) previous_ = std::string(old);
    SOFTDECA_PETSC(PetscOptionsSetValue(nullptr, name.c_str(), value.c_str()));
  }
  ~ScopedPetscOption() {
    if (previous_) PetscOptionsSetValue(nullptr, name_.c_str(), previous_->c_str());
    else PetscOptionsClearValue(nullptr, name_.c_str());
  }
  ScopedPetscOption(const ScopedPetscOption&) = delete;
  ScopedPetscOption& operator=(const ScopedPetscOption&) = delete;

 private:
  std::string name_;
  std::optional<std::string> previous_;
};

bool is_face_region(int label) {
  const std::string& n = face_region_names()[static_cast<std::size_t>(label)];
  return n != "neck" && n != "scalp";
}

bool same_resolution(const FemSetting& s, int level, int layers) { return s.level == level && s.layers == layers; }
bool is_default_setting(const FemSetting& s) { return s.tolerance == 0.0 && s.linear_solver == "auto"; }

/// Compares two rest skins (one topology, the same positions to 1e-6 mm).
void check_same_skin(const TriMesh& a, const TriMesh& b, const std::string& what) {
  if (a.V.rows() != b.V.rows() || a.F.rows() != b.F.rows() || (a.V - b.V).cwiseAbs().maxCoeff() > 1e-6)
    throw std::runtime_error("study accuracy: the skin of " + what +
                             " differs from the first resolution's (the comparison needs one skin topology)");
}

}  // namespace

std::string FemSetting::label() const {
  std::string l = resolution_label(level, layers);
  if (tolerance > 0.0) l += " tol " + format_value("%.0e", tolerance);
  if (linear_solver != "auto") l += " " + linear_solver;
  return l;
}

SolveControls FemSetting::controls() const {
  SolveControls c = head_frame_controls();
  c.linear_solver = linear_solver;
  if (tolerance > 0.0) {
    c.rtol = tolerance;
    c.atol = 1e-2 * tolerance;
  }
  return c;
}

Json FemSetting::to_json() const {
  const SolveControls c = controls();
  return {{"level", level},
          {"layers", layers},
          {"tolerance", tolerance > 0.0 ? Json(tolerance) : Json("default")},
          {"snes_rtol", c.rtol},
          {"snes_atol", c.atol},
          {"ksp_rtol", tolerance > 0.0 ? Json(tolerance) : Json("default (1e-6 unless -ksp_rtol)")},
          {"linear_solver", linear_solver}};
}

std::vector<FemSetting> AccuracyDesign::settings() const {
  std::vector<FemSetting> all;
  auto add = [&](const FemSetting& s) {
    for (const FemSetting& t : all)
      if (t.level == s.level && t.layers == s.layers && t.tolerance == s.tolerance && t.linear_solver == s.linear_solver) return;
    all.push_back(s);
  };
  for (const auto& [l, k] : resolutions) add({l, k, 0.0, "auto"});
  for (double t : tolerances) add({base.first, base.second, t, "auto"});
  for (const std::string& s : solvers) add({base.first, base.second, 0.0, s});
  // The reference is not a candidate setting: drop an identical grid entry, then group.
  all.erase(std::remove_if(all.begin(), all.end(), [&](const FemSetting& s) {
              return same_resolution(s, reference.level, reference.layers) && s.tolerance == reference.tolerance &&
                     s.linear_solver == reference.linear_solver;
            }), all.end());
  all.push_back(reference);
  std::stable_sort(all.begin(), all.end(), [](const FemSetting& a, const FemSetting& b) {
    return std::make_pair(a.level, a.layers) < std::make_pair(b.level, b.layers);
  });
  // The reference last within its resolution group.
  auto it = std::find_if(all.begin(), all.end(), [&](const FemSetting& s) {
    return same_resolution(s, reference.level, reference.layers) && s.tolerance == reference.tolerance &&
           s.linear_solver == reference.linear_solver;
  });
  FemSetting ref = *it;
  all.erase(it);
  auto end_of_group = std::find_if(all.begin(), all.end(), [&](const FemSetting& s) {
    return std::make_pair(s.level, s.layers) > std::make_pair(reference.level, reference.layers);
  });
  all.insert(end_of_group, ref);
  return all;
}

std::vector<FemRun> run_fem_settings(const std::vector<FemSetting>& settings, const std::vector<NamedExpression>& frames,
                                     const std::filesystem::path& cache, MPI_Comm comm, const AccuracyProgress& progress,
                                     lhm::HeadModel* reference_head, const lhm::ModelOptions& model_options) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  std::vector<FemRun> runs;
  std::optional<TriMesh> first_skin;
  const HeadMaterials materials;  // the defaults
  std::size_t i = 0, settings_done = 0;
  while (i < settings.size()) {
    const int level = settings[i].level, layers = settings[i].layers;
    std::size_t group_end = i;
    while (group_end < settings.size() && same_resolution(settings[group_end], level, layers)) ++group_end;
    Timer build;
    const std::string res = resolution_label(level, layers);
    const lhm::HeadModel model = cached_template(level, layers, cache.empty() ? cache : cache / res, "study accuracy",
                                                       model_options);
    HeadSolver solver(model, {"elasticity", "muscles", "jaw"}, comm, "study accuracy");
    const double build_seconds = build.seconds();
    if (first_skin) check_same_skin(*first_skin, model.skin, res);
    else first_skin = model.skin;
    for (; i < group_end; ++i) {
      FemRun run;
      run.setting = settings[i];
      run.tets = model.tets.mesh.num_tets();
      run.dofs = 3 * model.tets.mesh.num_nodes();
      run.ranks = ranks;
      run.build_seconds = build_seconds;
      const SolveControls controls = run.setting.controls();
      std::optional<ScopedPetscOption> ksp_rtol;
      if (run.setting.tolerance > 0.0) ksp_rtol.emplace("-ksp_rtol", format_value("%.3g", run.setting.tolerance));
      for (std::size_t f = 0; f < frames.size(); ++f) {
        MPI_Barrier(comm);  // every rank starts the clock together
        Timer t;
        SampleResult r = solver.solve(materials, frames[f].w, controls);
        run.seconds.push_back(t.seconds());
        run.skin.push_back(std::move(r.skin));
        run.embedded.push_back(std::move(r.embedded));
        run.linear.push_back(std::move(r.linear));
        run.stats.push_back(r.stats);
        if (progress) progress(settings_done, settings.size(), run, f);
      }
      ++settings_done;
      runs.push_back(std::move(run));
    }
    if (reference_head && group_end == settings.size()) *reference_head = model;
  }
  return runs;
}

namespace {

AccuracyPoint point_of_run(const FemRun& run, bool detail, const std::string& kind, const std::string& factor) {
  AccuracyPoint p;
  p.label = run.setting.label() + (detail ? "" : " no detail");
  p.kind = kind;
  p.factor = factor;
  p.settings = run.setting.to_json();
  p.settings["skin_detail"] = detail;
  p.settings["dofs"] = run.dofs;
  p.settings["build_seconds"] = run.build_seconds;
  p.tets = run.tets;
  p.ranks = run.ranks;
  p.skin = detail ? run.skin : run.embedded;
  double its = 0.0;
  for (std::size_t f = 0; f < run.seconds.size(); ++f) {
    p.ms.push_back(1e3 * run.seconds[f]);
    p.valid.push_back(run.stats[f].valid);
    its += run.stats[f].newton_iterations;
  }
  p.newton_iterations = run.seconds.empty() ? 0.0 : its / static_cast<double>(run.seconds.size());
  return p;
}

}  // namespace

std::vector<AccuracyPoint> fem_points(const std::vector<FemRun>& runs, const AccuracyDesign& design) {
  std::vector<AccuracyPoint> out;
  auto in_grid = [&](const FemSetting& s) {
    if (!is_default_setting(s)) return false;
    for (const auto& [l, k] : design.resolutions)
      if (same_resolution(s, l, k)) return true;
    return false;
  };
  for (const FemRun& run : runs) {
    const FemSetting& s = run.setting;
    const bool is_reference = same_resolution(s, design.reference.level, design.reference.layers) &&
                              s.tolerance == design.reference.tolerance && s.linear_solver == design.reference.linear_solver;
    std::string factor = is_reference ? "reference" : in_grid(s) ? "resolution" : s.tolerance > 0.0 ? "tolerance" : "linear_solver";
    out.push_back(point_of_run(run, true, is_reference ? "reference" : "fem", factor));
    out.back().candidate = !is_reference;
  }
  for (const FemRun& run : runs) {
    const FemSetting& s = run.setting;
    const bool is_reference = same_resolution(s, design.reference.level, design.reference.layers) &&
                              s.tolerance == design.reference.tolerance && s.linear_solver == design.reference.linear_solver;
    if (is_reference || in_grid(s)) out.push_back(point_of_run(run, false, "fem-no-detail", "skin_detail"));
    if (is_reference) out.back().candidate = false;
  }
  return out;
}

AccuracyPoint linear_rig_point(const lhm::HeadModel& head, const std::vector<NamedExpression>& frames, int repeats) {
  AccuracyPoint p;
  p.label = "linear rig";
  p.kind = "linear";
  p.factor = "rig";
  p.settings = {{"repeats", repeats}, {"what", "lhm::linear_rig: skin + sum_i w_i D_i"}};
  for (const NamedExpression& e : frames) {
    std::vector<double> ms;
    RowMatX3d x;
    for (int k = 0; k < repeats; ++k) {
      Timer t;
      x = lhm::linear_rig(head, e.w);
      ms.push_back(1e3 * t.seconds());
    }
    std::nth_element(ms.begin(), ms.begin() + static_cast<long>(ms.size() / 2), ms.end());
    p.ms.push_back(ms[ms.size() / 2]);
    p.skin.push_back(std::move(x));
    p.valid.push_back(1);
  }
  return p;
}

double ms_per_frame(const AccuracyPoint& p, const std::vector<char>& frame_used) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t f = 0; f < p.ms.size(); ++f)
    if (frame_used[f]) sum += p.ms[f], ++n;
  return n ? sum / n : 0.0;
}

PointErrors skin_errors(const std::vector<RowMatX3d>& skin, const std::vector<RowMatX3d>& reference,
                        const std::vector<char>& frame_used, const Eigen::VectorXi& region) {
  const std::size_t regions = face_region_names().size();
  std::vector<double> face;
  std::vector<std::vector<double>> per_region(regions);
  PointErrors e;
  for (std::size_t f = 0; f < skin.size(); ++f) {
    std::vector<double> frame_face;
    if (frame_used[f]) {
      // e_fv = |x_fv - x^ref_fv|
      const Eigen::VectorXd d = (skin[f] - reference[f]).rowwise().norm();
      for (Eigen::Index v = 0; v < d.size(); ++v) {
        const int r = region(v);
        per_region[static_cast<std::size_t>(r)].push_back(d(v));
        if (is_face_region(r)) frame_face.push_back(d(v));
      }
      face.insert(face.end(), frame_face.begin(), frame_face.end());
    }
    e.frames.push_back(error_stats(frame_face));
  }
  e.face = error_stats(face);
  for (auto& r : per_region) e.regions.push_back(error_stats(r));
  return e;
}

std::vector<char> pareto_front(const std::vector<double>& cost, const std::vector<double>& error,
                               const std::vector<char>& exclude) {
  const std::size_t n = cost.size();
  std::vector<char> front(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (exclude[i]) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < n && !dominated; ++j)
      dominated = j != i && !exclude[j] && cost[j] <= cost[i] && error[j] <= error[i] &&
                  (cost[j] < cost[i] || error[j] < error[i]);
    front[i] = !dominated;
  }
  return front;
}

std::vector<ConvergenceStep> convergence_steps(const std::vector<FemRun>& runs, const AccuracyDesign& design,
                                               const std::vector<char>& frame_used, const Eigen::VectorXi& region) {
  // The run standing for resolution (L, K): its default setting, or the reference at its own.
  auto find = [&](int level, int layers) -> const FemRun* {
    const FemRun* found = nullptr;
    for (const FemRun& r : runs)
      if (same_resolution(r.setting, level, layers) && is_default_setting(r.setting)) found = &r;
    if (found) return found;
    for (const FemRun& r : runs)
      if (same_resolution(r.setting, level, layers) && same_resolution(design.reference, level, layers) &&
          r.setting.tolerance == design.reference.tolerance && r.setting.linear_solver == design.reference.linear_solver)
        return &r;
    return nullptr;
  };
  std::vector<ConvergenceStep> out;
  std::vector<std::pair<int, int>> grid = design.resolutions;
  std::sort(grid.begin(), grid.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.second, a.first) < std::make_pair(b.second, b.first);
  });
  for (const auto& [l, k] : grid) {
    const FemRun* coarse = find(l, k);
    const FemRun* fine = find(l + 1, k);
    if (!coarse || !fine) continue;
    out.push_back({coarse->setting.label(), fine->setting.label(),
                   skin_errors(coarse->skin, fine->skin, frame_used, region).face});
  }
  return out;
}

namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
std::string setting_text(const Json& s, const char* key) {
  if (!s.contains(key)) return "";
  const Json& v = s[key];
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return format_value("%.3g", v.get<double>());
  return "";
}
/// A CSV cell: quoted when it holds a comma or a quote.
std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

AccuracyTables accuracy_tables(const std::vector<AccuracyPoint>& points, const std::vector<PointErrors>& errors,
                               const std::vector<char>& pareto, const std::vector<ConvergenceStep>& convergence,
                               const std::vector<NamedExpression>& frames, const std::vector<char>& frame_used,
                               const std::string& title) {
  const auto& region_names = face_region_names();
  AccuracyTables t;
  t.rows = Json::array();
  t.csv = "label,kind,factor,level,layers,tolerance,linear_solver,skin_detail,tets,ranks,ms_per_frame,"
          "ms_per_frame_median,frames,valid_frames,newton_iterations_mean,face_mean_mm,face_p95_mm,face_max_mm,pareto";
  for (const std::string& r : region_names) t.csv += ",region_" + r + "_mean_mm";
  t.csv += "\n";
  t.markdown = "# " + title + "\n\n";
  t.markdown += "| point | varies | tets | ms / frame | face mean mm | p95 mm | max mm | worst region (mean mm) | valid frames | Newton its | Pareto |\n";
  t.markdown += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::string regions_md = "| point |";
  for (const std::string& r : region_names) regions_md += " " + r + " |";
  regions_md += "\n|---|";
  for (std::size_t r = 0; r < region_names.size(); ++r) regions_md += "---|";
  regions_md += "\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const AccuracyPoint& p = points[i];
    const PointErrors& e = errors[i];
    int valid = 0;
    for (char v : p.valid) valid += v != 0;
    std::size_t worst = 0;
    for (std::size_t r = 0; r < e.regions.size(); ++r)
      if (is_face_region(static_cast<int>(r)) && e.regions[r].mean > e.regions[worst].mean) worst = r;
    const double ms = ms_per_frame(p, frame_used);
    std::vector<double> used_ms;
    for (std::size_t f = 0; f < p.ms.size(); ++f)
      if (frame_used[f]) used_ms.push_back(p.ms[f]);
    Json row{{"label", p.label}, {"kind", p.kind}, {"factor", p.factor}, {"settings", p.settings},
             {"tets", p.tets}, {"ranks", p.ranks}, {"ms_per_frame", ms}, {"ms_per_frame_median", median_of(used_ms)},
             {"ms", p.ms}, {"valid_frames", valid}, {"newton_iterations_mean", p.newton_iterations},
             {"face", e.face.json()}, {"pareto_candidate", p.candidate}, {"pareto", static_cast<bool>(pareto[i])}};
    Json reg = Json::object(), fr = Json::object();
    for (std::size_t r = 0; r < e.regions.size(); ++r) reg[region_names[r]] = e.regions[r].json();
    for (std::size_t f = 0; f < e.frames.size(); ++f)
      if (frame_used[f]) fr[frames[f].name] = e.frames[f].json();
    row["regions"] = reg;
    row["frames"] = fr;
    t.rows.push_back(row);

    t.csv += csv_cell(p.label) + "," + p.kind + "," + p.factor + "," + setting_text(p.settings, "level") + "," +
             setting_text(p.settings, "layers") + "," + setting_text(p.settings, "tolerance") + "," +
             setting_text(p.settings, "linear_solver") + "," + setting_text(p.settings, "skin_detail") + "," +
             std::to_string(p.tets) + "," + std::to_string(p.ranks) + "," + format_value("%.6g", ms) + "," +
             format_value("%.6g", median_of(used_ms)) + "," + std::to_string(used_ms.size()) + "," + std::to_string(valid) + "," +
             format_value("%.3g", p.newton_iterations) + "," + format_value("%.6g", e.face.mean) + "," + format_value("%.6g", e.face.p95) + "," +
             format_value("%.6g", e.face.max) + "," + (pareto[i] ? "1" : "0");
    for (const ErrorStats& r : e.regions) t.csv += "," + format_value("%.6g", r.mean);
    t.csv += "\n";

    t.markdown += "| " + p.label + " | " + p.factor + " | " + (p.tets ? std::to_string(p.tets) : "-") + " | " +
                  format_value(ms < 10 ? "%.3g" : "%.0f", ms) + " | " + format_value("%.3f", e.face.mean) + " | " + format_value("%.3f", e.face.p95) +
                  " | " + format_value("%.3f", e.face.max) + " | " + region_names[worst] + " (" + format_value("%.3f", e.regions[worst].mean) +
                  ") | " + std::to_string(valid) + "/" + std::to_string(p.valid.size()) + " | " +
                  (p.newton_iterations > 0 ? format_value("%.1f", p.newton_iterations) : "-") + " | " + (pareto[i] ? "**yes**" : "") +
                  " |\n";
    regions_md += "| " + p.label + " |";
    for (const ErrorStats& r : e.regions) regions_md += " " + format_value("%.3f", r.mean) + " |";
    regions_md += "\n";
  }
  t.markdown += "\nError: skin vertex distance to the reference (mm) over the face regions (all but neck and scalp), "
                "every frame where the reference is valid; time: wall ms per frame (mean over the same frames; `valid frames` counts the point's own valid states over all frames).\n";
  t.markdown += "\n## Pareto front (cheapest first)\n\n| point | ms / frame | face mean mm | p95 mm |\n|---|---|---|---|\n";
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (pareto[i]) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return ms_per_frame(points[a], frame_used) < ms_per_frame(points[b], frame_used);
  });
  for (std::size_t i : order)
    t.markdown += "| " + points[i].label + " | " + format_value("%.4g", ms_per_frame(points[i], frame_used)) + " | " +
                  format_value("%.3f", errors[i].face.mean) + " | " + format_value("%.3f", errors[i].face.p95) + " |\n";
  t.markdown += "\n## Convergence: level L against level L+1 (face, mm)\n\n| coarse | fine | mean | p95 | max |\n|---|---|---|---|---|\n";
  for (const ConvergenceStep& c : convergence)
    t.markdown += "| " + c.coarse + " | " + c.fine + " | " + format_value("%.3f", c.face.mean) + " | " + format_value("%.3f", c.face.p95) +
                  " | " + format_value("%.3f", c.face.max) + " |\n";
  t.markdown += "\n## Mean error per region (mm)\n\n" + regions_md;
  t.markdown += "\n## Frames\n\n| frame | group | weights | used |\n|---|---|---|---|\n";
  for (std::size_t f = 0; f < frames.size(); ++f)
    t.markdown += "| " + frames[f].name + " | " + expression_group(frames[f].name) + " | " + frames[f].weights + " | " +
                  (frame_used[f] ? "yes" : "no (reference not valid)") + " |\n";
  return t;
}

}  // namespace softdeca::fem
