// softdeca fit: fit the layered head model to a skin in template topology.
#include <filesystem>

#include "cli/command.hpp"
#include "cli/model_source.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "lhm/geometry.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/rig.hpp"

namespace softdeca::cli {

/// Reads a skin and checks what needs no template: readable, finite, closed manifold, free of
/// self-intersections. InputError naming the file otherwise.
TriMesh read_fit_skin(const std::string& file) {
  TriMesh skin = read_surface(file);  // unreadable, non-triangles, NaN/inf
  if (!skin.V.allFinite()) throw InputError(file, "vertices", "non-finite coordinates");
  validate_closed_manifold(skin, file, "skin");
  const int self = lhm::count_self_intersections(skin);
  if (self > 0)
    throw InputError(file, "skin", std::to_string(self) + " pairs of faces intersect (expected a surface without self-intersections)");
  return skin;
}

/// Checks that `skin` is in the topology of `tmpl` (same vertex count, same faces in order).
void check_template_topology(const TriMesh& skin, const lhm::HeadModel& tmpl, const std::string& file) {
  if (skin.num_vertices() != tmpl.skin.num_vertices())
    throw InputError(file, "vertices", "has " + std::to_string(skin.num_vertices()) + " vertices, the template has " +
                                           std::to_string(tmpl.skin.num_vertices()) + " (expected template topology)");
  if (skin.num_faces() != tmpl.skin.num_faces() || skin.F != tmpl.skin.F)
    throw InputError(file, "faces", "has " + std::to_string(skin.num_faces()) + " faces, not the template's " +
                                        std::to_string(tmpl.skin.num_faces()) + " in template order (expected template topology)");
}

void register_fit(Registrar& r) {
  static std::string skin_file, out, tmpl_dir, name;
  static lhm::FitOptions opt;
  static int level = lhm::TemplateOptions{}.level;
  CLI::App* sub = r.add("fit", "fit the layered head model to a skin in template topology (OBJ or PLY)", [] {
    // Every numeric option first (exit 2 before any work; --level was once checked only deep in
    // build_template, by a std::invalid_argument, so a bad level exited 1).
    check_option(fem::scene_parameter("head", "level"), level, "--level");
    check_option(fit_centres_option(), opt.max_centres, "--centres");
    check_option(fit_min_thickness_option(), opt.min_thickness_mm, "--min-thickness");
    if (!std::filesystem::exists(skin_file)) throw InputError(skin_file, "", "file not found");
    const TriMesh skin = read_fit_skin(skin_file);
    StagedOutput staged(out);
    Timer total;
    const lhm::HeadModel tmpl = template_model(tmpl_dir, level);
    const double t_template = total.seconds();
    check_template_topology(skin, tmpl, skin_file);
    const std::string id = name.empty() ? std::filesystem::path(skin_file).stem().string() : name;
    Timer timer;
    Json report;
    const lhm::HeadModel model = lhm::fit_model(tmpl, skin, id, opt, &report);
    const double t_fit = timer.seconds();
    timer.reset();
    Json summary = lhm::check_model(model);
    const double t_check = timer.seconds();
    timer.reset();
    lhm::write_model_folder(model, staged.staging());
    report["timings_s"]["fit_total"] = t_fit;
    report["timings_s"]["template"] = t_template;
    report["timings_s"]["checks"] = t_check;
    report["timings_s"]["write"] = timer.seconds();
    summary["identity"] = id;
    summary["skin"] = skin_file;
    summary["template"] = tmpl_dir.empty() ? "built in memory (level " + std::to_string(level) + ")" : tmpl_dir;
    summary["options"] = {{"centres", opt.max_centres}, {"min_thickness_mm", opt.min_thickness_mm}};
    summary["fit"] = report["fit"];
    summary["timings_s"] = report["timings_s"];
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    const bool ok = summary["ok"].get<bool>();
    if (!ok)
      for (const auto& p : summary["problems"]) log::error("fit check failed: %s", p.get<std::string>().c_str());
    log::info("fit %s: %s in %.2f s (%s)", id.c_str(), ok ? "ok" : "NOT ok", t_fit, out.c_str());
    return ok ? kExitOk : kExitFailure;
  });
  sub->add_option("--skin", skin_file, "skin surface in template topology (.obj or .ply)")->required();
  sub->add_option("--out", out, "output model folder")->required();
  sub->add_option("--template", tmpl_dir, "template model folder (default: build the template in memory)");
  sub->add_option("--level", level,
                  "wrap level of the in-memory template, " + fem::scene_parameter("head", "level").range_text())
      ->capture_default_str();
  sub->add_option("--name", name, "identity name (default: the skin file's stem)");
  sub->add_option("--centres", opt.max_centres,
                  fit_centres_option().help + ", " + fit_centres_option().range_text())
      ->capture_default_str();
  sub->add_option("--min-thickness", opt.min_thickness_mm,
                  fit_min_thickness_option().help + ", " + fit_min_thickness_option().range_text())
      ->capture_default_str();
}

}  // namespace softdeca::cli
