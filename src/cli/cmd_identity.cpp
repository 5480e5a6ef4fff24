// softdeca identity: sample the procedural identity space, write skins in template topology.
#include <cstdio>
#include <filesystem>

#include "cli/command.hpp"
#include "cli/model_source.hpp"
#include "cli/option_ranges.hpp"
#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "lhm/geometry.hpp"
#include "lhm/rig.hpp"

namespace softdeca::cli {

void register_identity(Registrar& r) {
  static std::uint64_t seed = 0;
  static int count = 1, level = lhm::TemplateOptions{}.level;
  static std::string out, model_dir;
  CLI::App* sub = r.add("identity", "sample identities (skins in template topology) from the identity space", [] {
    check_option(identity_count_option(), count, "--count");  // every numeric option before any work
    check_option(fem::scene_parameter("head", "level"), level, "--level");
    StagedOutput staged(out);
    const lhm::HeadModel tmpl = template_model(model_dir, level);
    const auto coeffs = lhm::sample_identities(seed, count);
    Json ids = Json::array();
    bool all_ok = true;
    for (int i = 0; i < count; ++i) {
      char file[32];
      std::snprintf(file, sizeof file, "identity_%03d.obj", i);
      const TriMesh skin = lhm::identity_skin(tmpl, coeffs[i]);
      Json c = Json::object();
      for (std::size_t k = 0; k < lhm::identity_mode_names().size(); ++k) c[lhm::identity_mode_names()[k]] = coeffs[i](k);
      std::string manifold = "ok";
      try {
        validate_closed_manifold(skin, file, "skin");
      } catch (const InputError& e) {
        manifold = e.what();
      }
      const int self = lhm::count_self_intersections(skin);
      const bool ok = manifold == "ok" && self == 0;
      all_ok = all_ok && ok;
      write_obj(staged.path(file), skin);
      ids.push_back({{"file", file}, {"coefficients", c}, {"closed_manifold", manifold},
                     {"self_intersections", self}, {"volume_ml", enclosed_volume(skin) / 1000.0}, {"ok", ok}});
      log::info("identity %d: %s (%d self-intersections)", i, ok ? "ok" : "NOT ok", self);
    }
    Json modes = Json::array();
    for (const auto& m : lhm::identity_modes())
      modes.push_back({{"name", m.name}, {"sigma_mm", m.sigma_mm}, {"description", m.description}});
    Json summary = {{"ok", all_ok}, {"seed", seed}, {"count", count},
                    {"template", model_dir.empty() ? "built in memory (level " + std::to_string(level) + ")" : model_dir},
                    {"template_vertices", tmpl.skin.num_vertices()}, {"prior", "coefficients ~ N(0, 1) per mode (units of sigma)"},
                    {"modes", modes}, {"identities", ids}};
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    return all_ok ? kExitOk : kExitFailure;
  });
  sub->add_option("--seed", seed, "random seed (std::mt19937_64)")->capture_default_str();
  sub->add_option("--count", count,
                  "number of identities, " + identity_count_option().range_text())
      ->capture_default_str();
  sub->add_option("--model", model_dir, "template model folder (default: build the template in memory)");
  sub->add_option("--level", level,
                  "wrap level of the in-memory template, " + fem::scene_parameter("head", "level").range_text())
      ->capture_default_str();
  sub->add_option("--out", out, "output folder")->required();
}

}  // namespace softdeca::cli
