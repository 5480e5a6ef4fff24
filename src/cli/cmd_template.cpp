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
#include "lhm/model_folder.hpp"

namespace softdeca::cli {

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
  sub->add_option("--level", opt.level, "icosphere level of the wraps, 1..6 (4: 2562 vertices)")->capture_default_str();
  sub->add_option("--layers", opt.layers, "radial tet layers per tissue layer, 1..8")->capture_default_str();
  sub->add_option("--skin-edge", opt.skin_edge_mm, "target skin edge length (mm)")->capture_default_str();
  sub->add_option("--out", out, "output folder")->required();
}

}  // namespace softdeca::cli
