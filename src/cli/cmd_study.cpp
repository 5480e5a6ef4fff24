// softdeca study KIND --out DIR ...: studies of the head FEM that take minutes to hours, with
// progress and ETA, writing DIR/summary.json and DIR/table.md. Each kind is one entry of
// studies() below (name, help, options, run), so `study accuracy` is one more entry.
//   stability  the hard cases of fem/stability.hpp (docs/stability.md) on the template at
//              --level / --layers: per case status, Newton iterations, cutbacks, min det F,
//              inverted tets, energy check, time.
#include <mpi.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/rank0.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/stability.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"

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
};
StabilityArgs& stability_args() {
  static StabilityArgs a;
  return a;
}

/// The template at the study's resolution: from CACHE/model.h5 when it matches, else built (and
/// written there). The activation cache follows it.
lhm::HeadModel study_head(const StabilityArgs& a) {
  lhm::TemplateOptions opt;
  opt.level = a.level;
  opt.layers = a.layers;
  if (!a.cache.empty() && std::filesystem::exists(std::filesystem::path(a.cache) / "model.h5")) {
    try {
      lhm::HeadModel m = lhm::load_model(a.cache);
      if (m.level == a.level && m.tets.layers_per_tissue == a.layers) {
        fem::set_activation_cache_file(std::filesystem::path(a.cache) / "activation.h5");
        return m;
      }
    } catch (const InputError& e) {
      log::warn("study: cache %s not usable (%s): rebuilding", a.cache.c_str(), e.what());
    }
  }
  log::info("study: building the template (level %d, %d layers)", a.level, a.layers);
  lhm::HeadModel m = lhm::build_template(opt);
  if (!a.cache.empty()) {
    lhm::replace_model(m, a.cache);
    fem::set_activation_cache_file(std::filesystem::path(a.cache) / "activation.h5");
  }
  return m;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string stability_table(const std::vector<fem::StabilityOutcome>& rows, const std::string& title) {
  std::string t = "# " + title + "\n\n";
  t += "| case | group | status | ok | start | Newton its | load steps | cutbacks | min det F | inverted tets | E solution / E rest | rig share | dV fat % | dV skin % | dV skin rig % | s | reason |\n";
  t += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& o : rows) {
    std::string why;
    const bool ok = fem::stability_ok(o, &why);
    const std::string ratio = o.energy_rest != 0.0 ? fmt("%.3g", o.energy_solution / o.energy_rest) : "-";
    t += "| " + o.name + " | " + o.group + " | " + o.status + " | " + (ok ? "yes" : "NO: " + why) + " | " + o.start + " | " +
         std::to_string(o.newton_iterations) + " | " + std::to_string(o.load_steps) + " | " +
         std::to_string(o.cutbacks) + " | " + fmt("%.3g", o.min_det_F) + " | " + std::to_string(o.inverted_tets) +
         " | " + ratio + " | " + fmt("%.3f", o.rig_share) + " | " + fmt("%.3f", o.fat_volume_change_percent) + " | " +
         fmt("%.3f", o.skin_volume_change_percent) + " | " + fmt("%.3f", o.linear_skin_volume_change_percent) + " | " +
         fmt("%.1f", o.seconds) + " | " +
         (o.valid ? "" : o.reason) + " |\n";
  }
  return t;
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
  const lhm::HeadModel model = study_head(a);
  fem::HeadSolver solver(model, {"elasticity", "muscles", "jaw"}, MPI_COMM_WORLD, "study stability");
  const auto cases = a.quick ? fem::quick_stability_cases() : fem::stability_cases();
  log::info("study stability: %zu cases, level %d, %d layers, %d tets, %d rank(s); solver built in %.1f s",
            cases.size(), a.level, a.layers, model.tets.mesh.num_tets(), size, solver.build_seconds());
  std::vector<fem::StabilityOutcome> rows;
  Json cases_json = Json::array();
  int ok_count = 0, valid_count = 0;
  Timer solving;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fem::StabilityOutcome o = fem::run_stability_case(solver, cases[k]);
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
  summary["tets"] = model.tets.mesh.num_tets();
  summary["ranks"] = size;
  summary["case_set"] = a.quick ? "quick" : "full";
  summary["cases_total"] = static_cast<long long>(cases.size());
  summary["cases_ok"] = ok_count;
  summary["cases_valid"] = valid_count;
  summary["material"] = fem::MaterialParams{}.model;
  summary["solver"] = solver.report();
  summary["one_vs_two_ranks"] = "not run by the study (tests/fem parallel tests check 1/2-rank agreement)";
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
    staged->commit();
  }
  log::info("study stability: %d/%zu ok, %d valid, %.0f s (%s)", ok_count, cases.size(), valid_count, total.seconds(),
            a.out.c_str());
  return ok_count == static_cast<int>(cases.size()) ? kExitOk : kExitFailure;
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
         s->allow_extras();
       },
       run_stability},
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
