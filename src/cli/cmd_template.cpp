// softdeca template: build the procedural template head model, check it, write it viewable.
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_layers.hpp"

namespace softdeca::cli {
namespace {

/// The skull with its faces reordered by part (part of a face = part of its first vertex), so
/// that each part is one OBJ group.
void write_skull_obj(const std::filesystem::path& path, const lhm::HeadModel& m) {
  const char* names[] = {"cranium", "mandible", "upper_teeth", "lower_teeth"};
  TriMesh sorted = m.skull;
  std::vector<int> order(m.skull.num_faces());
  std::iota(order.begin(), order.end(), 0);
  auto part = [&](int f) { return m.skull_part[m.skull.F(f, 0)]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return part(a) < part(b); });
  std::vector<ObjGroup> groups;
  for (std::size_t i = 0; i < order.size(); ++i) {
    sorted.F.row(i) = m.skull.F.row(order[i]);
    const int p = part(order[i]);
    if (groups.empty() || groups.back().name != names[p])
      groups.push_back({names[p], static_cast<int>(i), 0});
    ++groups.back().num_faces;
  }
  write_obj(path, sorted, groups);
}

void write_tets_vtu(const std::filesystem::path& path, const lhm::TetLayers& t) {
  const Eigen::VectorXd vol = lhm::tet_volumes(t.mesh), q = lhm::tet_mean_ratio(t.mesh);
  auto field = [](const char* name, const auto& v) {
    VtuField f{name, 1, {}};
    for (Eigen::Index i = 0; i < v.size(); ++i) f.values.push_back(static_cast<double>(v[i]));
    return f;
  };
  VtuField fibre{"fibre", 3, std::vector<double>(t.fibre.data(), t.fibre.data() + t.fibre.size())};
  write_vtu(path, t.mesh,
            {field("region", t.region), field("muscle", t.muscle), field("layer", t.layer),
             field("volume", vol), field("quality", q), fibre},
            {field("node_class", t.node_class)});
}

}  // namespace

void register_template(Registrar& r) {
  static lhm::TemplateOptions opt;
  static std::string out;
  CLI::App* sub = r.add("template", "build the procedural template head model (skin, skull, muscles, wraps, tets)", [] {
    if (opt.level < 1 || opt.level > 6)
      throw InputError("", "--level", "got " + std::to_string(opt.level) + ", expected 1..6");
    if (opt.layers < 1 || opt.layers > 8)
      throw InputError("", "--layers", "got " + std::to_string(opt.layers) + ", expected 1..8");
    if (!(opt.skin_edge_mm >= 0.5 && opt.skin_edge_mm <= 20.0))
      throw InputError("", "--skin-edge", "got " + std::to_string(opt.skin_edge_mm) + ", expected 0.5..20 mm");
    StagedOutput staged(out);
    Json timings;
    lhm::HeadModel model = lhm::build_template(opt, &timings);

    log::info("template: checks ...");
    Timer timer;
    Json summary = lhm::check_model(model);
    timings["checks"] = timer.seconds();

    log::info("template: writing %s ...", out.c_str());
    timer.reset();
    lhm::save_model(model, staged.staging());
    write_obj(staged.path("skin.obj"), model.skin);
    write_obj(staged.path("eyes.obj"), model.eyes);
    write_skull_obj(staged.path("skull.obj"), model);
    std::vector<ObjGroup> muscles;
    for (const auto& m : model.muscle_table) muscles.push_back({m.name, m.first_face, m.num_faces});
    write_obj(staged.path("muscles.obj"), model.muscles, muscles);
    write_obj(staged.path("skin_wrap.obj"), model.skin_wrap);
    write_obj(staged.path("muscle_wrap.obj"), model.muscle_wrap);
    write_obj(staged.path("skull_wrap.obj"), model.skull_wrap);
    write_tets_vtu(staged.path("tets.vtu"), model.tets);
    timings["write"] = timer.seconds();

    summary["options"] = {{"level", opt.level}, {"layers", opt.layers}, {"skin_edge_mm", opt.skin_edge_mm}};
    summary["timings_s"] = timings;
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    const bool ok = summary["ok"].get<bool>();
    if (!ok)
      for (const auto& p : summary["problems"]) log::error("template check failed: %s", p.get<std::string>().c_str());
    log::info("template: %s (%s)", ok ? "ok" : "NOT ok", out.c_str());
    return ok ? kExitOk : kExitFailure;
  });
  sub->add_option("--level", opt.level, "icosphere level of the wraps, 1..6 (4: 2562 vertices)")->capture_default_str();
  sub->add_option("--layers", opt.layers, "radial tet layers per tissue layer, 1..8")->capture_default_str();
  sub->add_option("--skin-edge", opt.skin_edge_mm, "target skin edge length (mm)")->capture_default_str();
  sub->add_option("--out", out, "output folder")->required();
}

}  // namespace softdeca::cli
