// softdeca import: the layered head model inside a rig in its own topology (glTF morph targets
// or a folder of OBJs with ARKit-named shapes); see docs/import.md.
#include <filesystem>

#include "cli/command.hpp"
#include "cli/model_source.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "lhm/import.hpp"
#include "lhm/model_folder.hpp"

namespace softdeca::cli {
namespace {

const fem::Param& import_iterations_option() {
  static const fem::Param p =
      fem::integer_param("import", "iterations", lhm::RegistrationOptions{}.iterations, 0, 100,
                         "softdeca import --iterations", "non-rigid closest-point iterations of the registration");
  return p;
}

}  // namespace

void register_import(Registrar& r) {
  static std::string rig_path, out, tmpl_dir, name, landmarks_file;
  static lhm::ImportOptions opt;
  static int level = lhm::TemplateOptions{}.level;
  CLI::App* sub = r.add("import", "fit the layered head model into a rig in its own topology (.glb/.gltf or OBJ folder)", [] {
    // Options and the rig first: every input error exits 2 before any work is written.
    check_option(fem::scene_parameter("head", "level"), level, "--level");
    check_option(fit_centres_option(), opt.fit.max_centres, "--centres");
    check_option(fit_min_thickness_option(), opt.fit.min_thickness_mm, "--min-thickness");
    check_option(import_iterations_option(), opt.registration.iterations, "--iterations");
    if (!opt.units.empty() && opt.units != "m" && opt.units != "cm" && opt.units != "mm")
      throw InputError("", "--units", "got '" + opt.units + "', expected m, cm or mm");
    if (!std::filesystem::exists(rig_path)) throw InputError(rig_path, "", "file not found");
    if (!landmarks_file.empty() && !std::filesystem::exists(landmarks_file))
      throw InputError(landmarks_file, "", "file not found");
    Timer total, timer;
    Json timings = Json::object();
    const lhm::SourceRig source = lhm::read_source_rig(rig_path);
    const lhm::PreparedRig rig = lhm::prepare_rig(source, opt);
    timings["read"] = timer.seconds();
    StagedOutput staged(out);
    timer.reset();
    const lhm::HeadModel tmpl = template_model(tmpl_dir, level);
    timings["template"] = timer.seconds();
    std::vector<std::pair<std::string, int>> landmarks;
    if (!landmarks_file.empty()) landmarks = lhm::read_landmark_file(landmarks_file, tmpl, rig.skin.num_vertices());
    const std::string id = name.empty() ? std::filesystem::path(rig_path).stem().string() : name;
    timer.reset();
    Json report;
    const lhm::HeadModel model = lhm::import_model(tmpl, rig, landmarks, opt, id, &report);
    timings["import_total"] = timer.seconds();
    for (const auto& [k, v] : report["timings_s"].items()) timings[k] = v;
    timer.reset();
    Json summary = lhm::check_model(model);
    timings["checks"] = timer.seconds();
    timer.reset();
    lhm::write_model_folder(model, staged.staging());
    timings["write"] = timer.seconds();
    timings["total"] = total.seconds();
    summary["identity"] = id;
    summary["rig"] = rig.report;
    summary["template"] = tmpl_dir.empty() ? "built in memory (level " + std::to_string(level) + ")" : tmpl_dir;
    summary["options"] = {{"centres", opt.fit.max_centres},
                          {"min_thickness_mm", opt.fit.min_thickness_mm},
                          {"iterations", opt.registration.iterations},
                          {"landmarks", landmarks_file.empty() ? "automatic" : landmarks_file}};
    summary["registration"] = report["registration"];
    summary["landmarks"] = report["landmarks"];
    summary["outer_skin"] = report["outer_skin"];
    summary["intersections"] = report["intersections"];
    summary["fit"] = report["fit"];
    summary["timings_s"] = timings;
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    const bool ok = summary["ok"].get<bool>();
    if (!ok)
      for (const auto& p : summary["problems"]) log::error("import check failed: %s", p.get<std::string>().c_str());
    log::info("import %s: %s in %.2f s, registration mean %.2f mm, max %.2f mm (%s)", id.c_str(), ok ? "ok" : "NOT ok",
              timings["total"].get<double>(), summary["registration"]["final_mean_distance_mm"].get<double>(),
              summary["registration"]["final_max_distance_mm"].get<double>(), out.c_str());
    return ok ? kExitOk : kExitFailure;
  });
  sub->add_option("rig", rig_path, "the rig: .glb/.gltf with morph targets, or a folder with neutral.obj and one OBJ per shape")
      ->required();
  sub->add_option("--out", out, "output model folder")->required();
  sub->add_option("--landmarks", landmarks_file, "JSON {\"nose_tip\": VERTEX, ...}: template landmarks on the rig's skin vertices");
  sub->add_option("--units", opt.units, "the rig's length unit: m, cm or mm (default: m for glTF, mm for OBJ)");
  sub->add_option("--skin-mesh", opt.skin_mesh, "name of the skin mesh (default: the largest mesh moved by the shapes)");
  sub->add_option("--template", tmpl_dir, "template model folder (default: build the template in memory)");
  sub->add_option("--level", level,
                  "wrap level of the in-memory template, " + fem::scene_parameter("head", "level").range_text())
      ->capture_default_str();
  sub->add_option("--name", name, "identity name (default: the rig file's stem)");
  sub->add_option("--iterations", opt.registration.iterations,
                  import_iterations_option().help + ", " + import_iterations_option().range_text())
      ->capture_default_str();
  sub->add_option("--centres", opt.fit.max_centres, fit_centres_option().help + ", " + fit_centres_option().range_text())
      ->capture_default_str();
  sub->add_option("--min-thickness", opt.fit.min_thickness_mm,
                  fit_min_thickness_option().help + ", " + fit_min_thickness_option().range_text())
      ->capture_default_str();
}

}  // namespace softdeca::cli
