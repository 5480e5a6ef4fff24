// softdeca template: build the procedural template head model, check it, write it viewable.
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/model_folder.hpp"

namespace softdeca::cli {

void register_template(Registrar& r) {
  static lhm::TemplateOptions opt;
  static std::string out;
  CLI::App* sub = r.add("template", "build the procedural template head model (skin, skull, muscles, wraps, tets)", [] {
    // The ranges of a head scene's [head] keys (fem/parameters.cpp), before any work.
    check_option(fem::scene_parameter("head", "level"), opt.level, "--level");
    check_option(fem::scene_parameter("head", "layers"), opt.layers, "--layers");
    check_option(fem::scene_parameter("head", "skin_edge_mm"), opt.skin_edge_mm, "--skin-edge");
    StagedOutput staged(out);
    Json timings;
    lhm::HeadModel model = lhm::build_template(opt, &timings);

    log::info("template: checks ...");
    Timer timer;
    Json summary = lhm::check_model(model);
    timings["checks"] = timer.seconds();

    log::info("template: writing %s ...", out.c_str());
    timer.reset();
    lhm::write_model_folder(model, staged.staging());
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
  sub->add_option("--level", opt.level,
                  "icosphere level of the wraps (4: 2562 vertices), " + fem::scene_parameter("head", "level").range_text())
      ->capture_default_str();
  sub->add_option("--layers", opt.layers,
                  "radial tet layers per tissue layer, " + fem::scene_parameter("head", "layers").range_text())
      ->capture_default_str();
  sub->add_option("--skin-edge", opt.skin_edge_mm,
                  "target skin edge length, " + fem::scene_parameter("head", "skin_edge_mm").range_text())
      ->capture_default_str();
  sub->add_option("--out", out, "output folder")->required();
}

}  // namespace softdeca::cli
