#include "fem/stability.hpp"

#include <cmath>

#include "core/timer.hpp"
#include "fem/scene.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {
namespace {

std::array<double, 52> weights(const std::string& text) { return lhm::parse_weights(text, "stability case"); }

StabilityCase material_case(const std::string& name, void (*change)(HeadMaterials&)) {
  StabilityCase c{name, "material", {}, weights("jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1")};
  change(c.materials);
  return c;
}

StabilityCase all_52() {
  StabilityCase c{"all_52", "combination", {}, {}};
  c.weights.fill(1.0);
  return c;
}

StabilityCase jaw_open_smile() {
  return {"jaw_open_smile", "jaw", {}, weights("jawOpen=1, mouthSmileLeft=1, mouthSmileRight=1")};
}

StabilityCase nu(double v) {
  StabilityCase c = material_case("nu_" + std::string(v == 0.49 ? "0.49" : "0.495"), [](HeadMaterials&) {});
  c.materials.fat.poisson = c.materials.muscle.poisson = v;
  return c;
}

StabilityCase fat_softer() {
  return material_case("fat_1000x_softer", [](HeadMaterials& m) { m.fat.youngs_kpa = m.muscle.youngs_kpa / 1000.0; });
}

StabilityCase muscle_strength_10() {
  return material_case("muscle_strength_10", [](HeadMaterials& m) { m.muscle_strength = 10.0; });
}

}  // namespace

std::vector<StabilityCase> stability_cases() {
  std::vector<StabilityCase> out;
  for (int i = 0; i < 52; ++i) {
    StabilityCase c{"single_" + lhm::arkit_names()[i], "single", {}, {}};
    c.weights[i] = 1.0;
    out.push_back(c);
  }
  out.push_back({"jaw_open", "jaw", {}, weights("jawOpen=1")});
  out.push_back(jaw_open_smile());
  out.push_back(all_52());
  out.push_back(nu(0.49));
  out.push_back(nu(0.495));
  out.push_back(fat_softer());
  out.push_back(material_case("fat_1000x_stiffer", [](HeadMaterials& m) { m.fat.youngs_kpa = 1000.0 * m.muscle.youngs_kpa; }));
  out.push_back(muscle_strength_10());
  return out;
}

std::vector<StabilityCase> quick_stability_cases() {
  return {all_52(), jaw_open_smile(), nu(0.49), nu(0.495), fat_softer(), muscle_strength_10()};
}

Json StabilityOutcome::to_json() const {
  return {{"name", name},
          {"group", group},
          {"status", status},
          {"reason", reason},
          {"start", start},
          {"converged", converged},
          {"valid", valid},
          {"finite", finite},
          {"newton_iterations", newton_iterations},
          {"load_steps", load_steps},
          {"cutbacks", cutbacks},
          {"min_det_F", min_det_F},
          {"inverted_tets", inverted_tets},
          {"energy_rest", energy_rest},
          {"energy_solution", energy_solution},
          {"energy_decreased", energy_decreased},
          {"rig_share", rig_share},
          {"fat_volume_change_percent", fat_volume_change_percent},
          {"skin_volume_change_percent", skin_volume_change_percent},
          {"linear_skin_volume_change_percent", linear_skin_volume_change_percent},
          {"seconds", seconds}};
}

StabilityOutcome run_stability_case(HeadSolver& solver, const StabilityCase& c, const SolveControls& controls) {
  Timer timer;
  StabilityOutcome o;
  o.name = c.name;
  o.group = c.group;
  const SampleResult r = solver.solve(c.materials, c.weights, controls);
  o.seconds = timer.seconds();
  o.converged = r.stats.converged;
  o.newton_iterations = r.stats.newton_iterations;
  o.load_steps = r.stats.load_steps;
  o.cutbacks = r.stats.cutbacks;
  std::vector<double> det_F, psi;
  solver.tet_fields(&det_F, &psi);
  o.inverted_tets = count_inverted(det_F);
  o.min_det_F = INFINITY;
  for (double d : det_F) o.min_det_F = std::min(o.min_det_F, d);
  const bool energies_finite = solver.energies(&o.energy_rest, &o.energy_solution);
  o.finite = r.skin.allFinite() && r.embedded.allFinite() && solver.node_positions().allFinite() && std::isfinite(o.min_det_F) && energies_finite;
  o.energy_decreased = energies_finite && o.energy_solution <= o.energy_rest;
  o.valid = state_is_valid(o.converged, o.finite, o.inverted_tets);
  o.status = o.valid ? "valid" : o.converged ? "invalid" : "failed";
  o.reason = r.stats.snes_reason;
  o.start = r.stats.start;
  if (!o.valid) o.reason += (o.reason.empty() ? "" : "; ") + invalid_reason(o.converged, o.finite, o.inverted_tets);
  const lhm::HeadModel& h = solver.head();
  o.rig_share = rig_share(h.skin.V, r.embedded, r.linear);
  const RowMatX3d X = solver.node_positions();
  o.fat_volume_change_percent = 100.0 * (solver.fat_volume(X) / solver.fat_volume(h.tets.mesh.V) - 1.0);
  const double rest_skin = enclosed_volume(h.skin);
  TriMesh skin = h.skin;
  skin.V = r.embedded;
  o.skin_volume_change_percent = 100.0 * (enclosed_volume(skin) / rest_skin - 1.0);
  skin.V = r.linear;
  o.linear_skin_volume_change_percent = 100.0 * (enclosed_volume(skin) / rest_skin - 1.0);
  return o;
}

bool stability_ok(const StabilityOutcome& o, std::string* why) {
  std::string w;
  if (!o.converged) {
    if (o.valid) w = "not converged but marked valid";
    else if (o.reason.empty()) w = "failed without a reason";
  } else {
    if (!(o.min_det_F > 0.0)) w = "min det F " + std::to_string(o.min_det_F) + " <= 0 (" + std::to_string(o.inverted_tets) + " inverted tets)";
    else if (!o.finite) w = "non-finite values";
    else if (!o.energy_decreased)
      w = "energy " + std::to_string(o.energy_solution) + " above the rest state's " + std::to_string(o.energy_rest);
  }
  if (why) *why = w;
  return w.empty();
}

}  // namespace softdeca::fem
