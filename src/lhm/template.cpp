// build_template(): the procedural template LHM, stage by stage (DESIGN §3).
#include <stdexcept>
#include <string>

#include "core/log.hpp"
#include "core/timer.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

HeadModel build_template(const TemplateOptions& options, Json* timings) {
  if (options.level < 1 || options.level > 6)
    throw std::invalid_argument("build_template: level must be in 1..6");
  if (options.layers < 1 || options.layers > 8)
    throw std::invalid_argument("build_template: layers must be in 1..8");
  HeadModel model;
  model.identity = "template";
  model.level = options.level;
  Json times = Json::object();
  auto stage = [&](const char* name, auto&& fn) {
    log::info("template: %s ...", name);
    Timer timer;
    fn();
    times[name] = timer.seconds();
    log::info("template: %s done in %.2f s", name, times[name].get<double>());
  };
  stage("geometry", [&] { build_template_geometry(model, options); });
  stage("wraps", [&] { build_wraps(model, options.level); });
  stage("tets", [&] { build_tet_layers(model, options.layers); });
  stage("embedding", [&] { embed_skin(model); });
  // LEAD-INTEGRATE(lhm-rig): enable once branch lhm-rig (build_template_blendshapes) is merged:
  // stage("blendshapes", [&] { build_template_blendshapes(model); });
  if (timings) *timings = times;
  return model;
}

}  // namespace softdeca::lhm
