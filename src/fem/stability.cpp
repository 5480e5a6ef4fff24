#include "fem/stability.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "core/timer.hpp"
#include "fem/activation.hpp"
#include "fem/contact.hpp"
#include "fem/expression_set.hpp"
#include "fem/parameters.hpp"
#include "fem/scene.hpp"
#include "lhm/import.hpp"
#include "lhm/mouth_cut.hpp"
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

const std::vector<std::string> kDefaultEffects{"elasticity", "muscles", "jaw"};

std::vector<std::string> with_default(std::initializer_list<const char*> extra) {
  std::vector<std::string> e = kDefaultEffects;
  e.insert(e.end(), extra.begin(), extra.end());
  return e;
}

// 5 g (mm/s^2) along axis (0 x, 1 y, 2 z) with sign; the reference is 1 g along -Y, so the load
// is the change rho (g - g_ref) (effects/gravity.cpp): 4 g more sag upright, 5 g + 1 g sideways.
std::array<double, 3> five_g(int axis, double sign) {
  std::array<double, 3> a{0.0, 0.0, 0.0};
  a[axis] = sign * 5.0 * 9810.0;
  return a;
}

StabilityCase gravity_5g(int axis, double sign) {
  const std::string name = std::string("gravity_5g_") + (sign > 0 ? "+" : "-") + "xyz"[axis];
  StabilityCase c{name, "gravity", {}, {}, with_default({"gravity"})};
  c.materials.gravity.acceleration = five_g(axis, sign);
  return c;
}

// The left half (+X) without activation, smiling, 5 g along -Y (upright, 4 g more sag).
StabilityCase paralysis_gravity() {
  StabilityCase c{"paralysis_left_gravity_5g", "paralysis", {}, weights("mouthSmileLeft=1, mouthSmileRight=1"),
                  with_default({"paralysis", "gravity"})};
  c.materials.paralysis.side = "left";
  c.materials.paralysis.level = 1.0;
  c.materials.gravity.acceleration = five_g(1, -1.0);
  return c;
}

StabilityCase fat_factor(double factor) {
  StabilityCase c = material_case(factor > 1 ? "fat_volume_1.5" : "fat_volume_0.7", [](HeadMaterials&) {});
  c.group = "weight";
  c.effects = with_default({"weight-change"});
  c.materials.weight_change.fat_volume_factor = factor;
  return c;
}

// A jump from the neutral face to `to` as one implicit time step of h seconds.
StabilityCase jump(const std::string& name, const std::string& to, const std::string& scheme, double h) {
  StabilityCase c{name, "jump", {}, weights(to), with_default({"inertia"})};
  c.materials.inertia.scheme = scheme;
  c.materials.inertia.time_step = h;
  return c;
}

// Every effect at once (inputs/scenes/all-effects.toml's settings): stiffer cheeks, softer lips,
// 10 % more fat, the left side paralysed, lying on the back, a 50 ms bdf2 jump to the demo.
StabilityCase all_effects() {
  StabilityCase c{"all_effects_jump_50ms", "effects", {}, weights("jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1"),
                  with_default({"local-materials", "weight-change", "paralysis", "gravity", "inertia"})};
  c.materials.local_materials.youngs_factor = {{"cheek_left", 2.0}, {"cheek_right", 2.0}, {"lips", 0.5}};
  c.materials.weight_change.fat_volume_factor = 1.1;
  c.materials.paralysis.side = "left";
  c.materials.gravity.acceleration = {0.0, 0.0, -9810.0};
  c.materials.inertia.scheme = "bdf2";
  c.materials.inertia.damping = 30.0;
  c.materials.inertia.time_step = 0.05;
  return c;
}

// The demo expression on the model fitted to the identity `sigma` sigma along `mode`.
StabilityCase identity(const std::string& mode, double sigma) {
  StabilityCase c = material_case("identity_" + mode + (sigma > 0 ? "_+3" : "_-3"), [](HeadMaterials&) {});
  c.group = "identity";
  c.identity_mode = mode;
  c.identity_sigma = sigma;
  return c;
}

StabilityCase imported(const std::string& rig, const std::string& name, const std::string& w) {
  StabilityCase c{"imported_ict_" + name, "imported", {}, {}};
  if (w == "all") c.weights.fill(1.0);
  else c.weights = weights(w);
  c.rig_file = rig;
  return c;
}

// The model key: "" (template), "mouth-cut" (the cut template), the rig file, or the identity
// mode and sigma.
std::string identity_key(const StabilityCase& c) {
  if (c.mouth_cut && (!c.rig_file.empty() || !c.identity_mode.empty()))
    throw std::invalid_argument("stability case " + c.name + ": the mouth cut is for the template only");
  if (c.mouth_cut) return "mouth-cut";
  if (!c.rig_file.empty()) return "import " + c.rig_file;
  return c.identity_mode.empty() ? "" : c.identity_mode + (c.identity_sigma >= 0 ? "+" : "") + format_number(c.identity_sigma);
}

bool has_effect(const StabilityCase& c, const std::string& name) {
  for (const std::string& e : c.effects)
    if (e == name) return true;
  return false;
}

// Lip contact on the template cut along the lip line: SHAPE at 1 with effect contact.
StabilityCase contact_case(const std::string& name, const std::string& w) {
  StabilityCase c{name, "contact", {}, weights(w)};
  c.effects = {"elasticity", "muscles", "jaw", "contact"};
  c.mouth_cut = true;
  return c;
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
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0}) out.push_back(gravity_5g(axis, sign));
  out.push_back(paralysis_gravity());
  out.push_back(fat_factor(1.5));
  out.push_back(fat_factor(0.7));
  out.push_back(jump("jump_smile_bdf2_50ms", "mouthSmileLeft=1, mouthSmileRight=1", "bdf2", 0.05));
  out.push_back(jump("jump_jaw_open_newmark_50ms", "jawOpen=1", "newmark", 0.05));
  StabilityCase all = jump("jump_all_52_euler_100ms", "", "euler", 0.1);
  all.weights.fill(1.0);
  out.push_back(all);
  out.push_back(all_effects());
  out.push_back(identity("head_width", 3.0));
  out.push_back(identity("jaw_width", -3.0));
  out.push_back(identity("soft_tissue_thickness", 3.0));
  out.push_back(identity("soft_tissue_thickness", -3.0));
  out.push_back(identity("chin_protrusion", -3.0));
  if (const std::string rig = imported_rig_file(); !rig.empty()) {
    out.push_back(imported(rig, "jaw_open", "jawOpen=1"));
    out.push_back(imported(rig, "demo", "jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1"));
    out.push_back(imported(rig, "all_52", "all"));
  }
  out.push_back(contact_case("contact_mouth_close", "mouthClose=1"));
  out.push_back(contact_case("contact_mouth_roll_upper", "mouthRollUpper=1"));
  out.push_back(contact_case("contact_mouth_roll_lower", "mouthRollLower=1"));
  out.push_back(contact_case("contact_mouth_press_left", "mouthPressLeft=1"));
  out.push_back(contact_case("contact_mouth_press_right", "mouthPressRight=1"));
  return out;
}

std::vector<StabilityCase> quick_stability_cases() {
  return {all_52(),     jaw_open_smile(),   nu(0.49),           nu(0.495),           fat_softer(),
          muscle_strength_10(), gravity_5g(2, 1.0), paralysis_gravity(), all_effects()};
}

std::string imported_rig_file() {
  const std::filesystem::path rig =
      std::filesystem::path(default_live_link_take()).parent_path() / "ict_facekit_arkit53.glb";
  return std::filesystem::exists(rig) ? rig.string() : std::string();
}

std::vector<std::string> case_effects(const StabilityCase& c) { return c.effects.empty() ? kDefaultEffects : c.effects; }

StabilitySolvers::StabilitySolvers(const lhm::HeadModel& model, MPI_Comm comm, std::string source)
    : model_(model), comm_(comm), source_(std::move(source)) {}

StabilitySolvers::~StabilitySolvers() = default;

HeadSolver& StabilitySolvers::for_case(const StabilityCase& c) {
  const std::vector<std::string> effects = case_effects(c);
  const std::string id = identity_key(c);
  std::string key = id.empty() ? "" : id + ":";
  for (std::size_t i = 0; i < effects.size(); ++i) key += (i ? "+" : "") + effects[i];
  for (Entry& e : solvers_)
    if (e.key == key) return *e.solver;
  if (id.empty()) {
    solvers_.push_back({key, std::make_unique<HeadSolver>(model_, effects, comm_, source_)});
    return *solvers_.back().solver;
  }
  const lhm::HeadModel* model = nullptr;
  for (const auto& [k, m] : identities_)
    if (k == id) model = m.get();
  if (!model && c.mouth_cut && model_.tets.lip_side.size() != 0) model = &model_;  // the study's model is cut already
  if (!model && c.mouth_cut) {
    auto cut = std::make_unique<lhm::HeadModel>(model_);
    lhm::apply_model_options(*cut, lhm::ModelOptions{true});
    identities_.emplace_back(id, std::move(cut));
    model = identities_.back().second.get();
  }
  if (!model && !c.rig_file.empty()) {  // softdeca import's steps, automatic landmarks
    const lhm::ImportOptions options;
    const lhm::PreparedRig rig = lhm::prepare_rig(lhm::read_source_rig(c.rig_file), options);
    Json report;
    identities_.emplace_back(id, std::make_unique<lhm::HeadModel>(lhm::import_model(model_, rig, {}, options, "ict", &report)));
    model = identities_.back().second.get();
  }
  if (!model) {
    const auto& names = lhm::identity_mode_names();
    const auto it = std::find(names.begin(), names.end(), c.identity_mode);
    if (it == names.end()) throw std::invalid_argument("stability case " + c.name + ": unknown identity mode " + c.identity_mode);
    Eigen::VectorXd coeffs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(names.size()));
    coeffs[it - names.begin()] = c.identity_sigma;
    identities_.emplace_back(id, std::make_unique<lhm::HeadModel>(lhm::fit_model(model_, lhm::identity_skin(model_, coeffs), id)));
    model = identities_.back().second.get();
  }
  // The activation cache file is the template's: the identity's activation is computed here only.
  const std::filesystem::path cache = activation_cache_file();
  set_activation_cache_file({});
  try {
    solvers_.push_back({key, std::make_unique<HeadSolver>(*model, effects, comm_, source_)});
  } catch (...) {
    set_activation_cache_file(cache);
    throw;
  }
  set_activation_cache_file(cache);
  return *solvers_.back().solver;
}

Json StabilitySolvers::report() const {
  Json j = Json::object();
  for (const Entry& e : solvers_) j[e.key] = e.solver->report();
  return j;
}

double StabilitySolvers::build_seconds() const {
  double s = 0.0;
  for (const Entry& e : solvers_) s += e.solver->build_seconds();
  return s;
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
          {"worst_tet_centroid", worst_tet_centroid},
          {"worst_tet_region", worst_tet_region},
          {"energy_rest", energy_rest},
          {"energy_solution", energy_solution},
          {"energy_decreased", energy_decreased},
          {"rig_share", rig_share},
          {"fat_volume_change_percent", fat_volume_change_percent},
          {"skin_volume_change_percent", skin_volume_change_percent},
          {"linear_skin_volume_change_percent", linear_skin_volume_change_percent},
          {"lip_self_intersections", lip_self_intersections < 0 ? Json(nullptr) : Json(lip_self_intersections)},
          {"linear_lip_self_intersections",
           linear_lip_self_intersections < 0 ? Json(nullptr) : Json(linear_lip_self_intersections)},
          {"seconds", seconds}};
}

StabilityOutcome run_stability_case(HeadSolver& solver, const StabilityCase& c, const SolveControls& controls) {
  Timer timer;
  StabilityOutcome o;
  o.name = c.name;
  o.group = c.group;
  std::string start_failure;
  if (has_effect(c, "inertia")) {  // the state jumped from: a static first solve of a new sequence
    solver.restart_sequence();
    const SampleResult s = solver.solve(c.materials, c.start_weights, controls);
    // An invalid first state is no history (effects/inertia.cpp): the jump would be static.
    if (!s.stats.valid) start_failure = "static start not valid (" + s.stats.snes_reason + "): no time step";
  }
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
  std::size_t worst = 0;
  for (std::size_t e = 0; e < det_F.size(); ++e)
    if (det_F[e] < o.min_det_F) o.min_det_F = det_F[worst = e];
  if (!det_F.empty()) {  // where it is: the rest centroid, to find the hard spot
    const lhm::TetLayers& tets = solver.head().tets;
    const auto e = static_cast<Eigen::Index>(worst);
    for (int k = 0; k < 3; ++k)
      o.worst_tet_centroid[k] = 0.25 * (tets.mesh.V(tets.mesh.T(e, 0), k) + tets.mesh.V(tets.mesh.T(e, 1), k) +
                                        tets.mesh.V(tets.mesh.T(e, 2), k) + tets.mesh.V(tets.mesh.T(e, 3), k));
    o.worst_tet_region = tets.region[e] == lhm::kFat ? "fat" : "muscle layer";
  }
  const bool energies_finite = solver.energies(&o.energy_rest, &o.energy_solution);
  o.finite = r.skin.allFinite() && r.embedded.allFinite() && solver.node_positions().allFinite() && std::isfinite(o.min_det_F) && energies_finite;
  o.energy_decreased = energies_finite && o.energy_solution <= o.energy_rest;
  o.valid = state_is_valid(o.converged, o.finite, o.inverted_tets);
  o.status = o.valid ? "valid" : o.converged ? "invalid" : "failed";
  o.reason = r.stats.snes_reason;
  o.start = r.stats.start;
  if (!o.valid) o.reason += (o.reason.empty() ? "" : "; ") + invalid_reason(o.converged, o.finite, o.inverted_tets);
  if (!start_failure.empty()) {  // judged as a failure: the case's time step did not run
    o.converged = o.valid = false;
    o.status = "failed";
    o.reason = start_failure + (o.reason.empty() ? "" : "; ") + o.reason;
  }
  const lhm::HeadModel& h = solver.head();
  o.skin = h.skin;
  o.skin.V = r.skin;
  o.rig_share = rig_share(h.skin.V, r.embedded, r.linear);
  const RowMatX3d X = solver.node_positions();
  o.fat_volume_change_percent = 100.0 * (solver.fat_volume(X) / solver.fat_volume(h.tets.mesh.V) - 1.0);
  const double rest_skin = enclosed_volume(h.skin);
  TriMesh skin = h.skin;
  skin.V = r.embedded;
  o.skin_volume_change_percent = 100.0 * (enclosed_volume(skin) / rest_skin - 1.0);
  skin.V = r.linear;
  o.linear_skin_volume_change_percent = 100.0 * (enclosed_volume(skin) / rest_skin - 1.0);
  if (has_effect(c, "contact")) {
    const std::vector<int> lips = contact::lip_faces(h);
    o.lip_self_intersections = contact::count_face_self_intersections(r.skin, h.skin.F, lips);
    o.linear_lip_self_intersections = contact::count_face_self_intersections(r.linear, h.skin.F, lips);
  }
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
    else if (o.lip_self_intersections > 0)
      w = std::to_string(o.lip_self_intersections) + " lip face pairs intersect with contact on";
  }
  if (why) *why = w;
  return w.empty();
}

}  // namespace softdeca::fem
