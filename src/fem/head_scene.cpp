// kind = "head" scenes: parse, build or load the head, solve every frame, write the outputs.
#include "fem/head_scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <petscsys.h>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/rank0.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/settings.hpp"
#include "fem/head_solver.hpp"
#include "fem/jaw.hpp"
#include "fem/parameters.hpp"
#include "fem/scene.hpp"
#include "fem/sequence.hpp"
#include "core/xdmf.hpp"
#include "lhm/gltf.hpp"
#include "lhm/model_folder.hpp"
#include "fem/template_cache.hpp"
#include "fem/contact.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

namespace {

/// Effect "inertia": the time step h = frame interval / substeps, the interval from
/// [inertia] frame_interval or the sequence's (uniform) frame times.
void set_inertia_time_step(HeadScene& sc, const std::string& file) {
  InertiaSettings& in = sc.materials.inertia;
  if (!sc.sequence)
    throw InputError(file, "effects", "'inertia' integrates frames in time: give a [sequence] (keys or a take)");
  double interval = in.frame_interval;
  if (interval == 0.0) {
    const std::vector<double>& t = sc.frame_times;
    interval = t.size() > 1 ? t[1] - t[0] : 1.0 / sc.sequence_info["fps"].get<double>();
    for (std::size_t i = 2; i < t.size(); ++i)
      if (std::abs(t[i] - t[i - 1] - interval) > 1e-9 * std::max(1.0, t[i]))
        throw InputError(file, "sequence", "effect 'inertia' needs uniformly spaced frames (frame " + std::to_string(i) +
                                               " is " + format_number(t[i] - t[i - 1]) + " s after the last, expected " +
                                               format_number(interval) + " s)");
  }
  if (!(interval > 0.0)) throw InputError(file, "inertia.frame_interval", "got " + format_number(interval) + ", expected > 0 s");
  in.time_step = interval / in.substeps;
}

}  // namespace

HeadScene parse_head_scene(const toml::table& t, const std::filesystem::path& path) {
  const std::string file = path.string();
  HeadScene sc;
  sc.file = path;
  check_keys(t, {"kind", "head", "materials", "weights", "frames", "sequence", "effects", "solver", "skull", "gravity", "paralysis",
                 "weight_change", "local_materials", "inertia", "contact"},
             file, "");

  // [head]
  const toml::table* head = get_table(t, "head", file, "head");
  if (!head) throw InputError(file, "head", "missing [head] table (model = \"template\" or a model folder)");
  check_keys(*head, {"model", "level", "layers", "skin_edge_mm", "cache", "skin_detail", "start", "mouth_cut", "linear_fat_volume"},
             file, "head.");
  sc.head = get_string_or(*head, "model", "template", file, "head.model");
  // Declared keys (fem/parameters.cpp): range-checked, defaults from the structs.
  auto read = [&](const toml::table& in, const char* table, const char* key, double fallback) {
    return param_at(in, scene_parameter(table, key), fallback, file, std::string(table) + "." + key);
  };
  lhm::TemplateOptions& opt = sc.template_options;
  opt.level = static_cast<int>(read(*head, "head", "level", opt.level));
  opt.layers = static_cast<int>(read(*head, "head", "layers", opt.layers));
  opt.skin_edge_mm = read(*head, "head", "skin_edge_mm", opt.skin_edge_mm);
  sc.cache = get_string_or(*head, "cache", "", file, "head.cache");
  sc.skin_detail = read(*head, "head", "skin_detail", sc.skin_detail ? 1.0 : 0.0) != 0.0;
  sc.linear_fat_volume = read(*head, "head", "linear_fat_volume", sc.linear_fat_volume ? 1.0 : 0.0) != 0.0;
  sc.model_options.mouth_cut = read(*head, "head", "mouth_cut", sc.model_options.mouth_cut ? 1.0 : 0.0) != 0.0;
  const std::string start = scene_parameter("head", "start")
                                .check_name(get_string_or(*head, "start", "shapes", file, "head.start"), file, "head.start");
  const SolveStart start_mode = start == "previous" ? SolveStart::kPrevious : start == "rest" ? SolveStart::kRest : SolveStart::kShapes;
  if (sc.head != "template") {
    if (!std::filesystem::exists(std::filesystem::path(sc.head) / "model.h5"))
      throw InputError(file, "head.model", "'" + sc.head + "' is neither \"template\" nor a folder with model.h5");
    if (head->get("level") || head->get("layers") || head->get("cache"))
      throw InputError(file, "head", "level, layers and cache apply only to model = \"template\"");
  }

  // [materials]
  if (const toml::table* m = get_table(t, "materials", file, "materials")) {
    check_keys(*m, {"fat", "muscle", "muscle_strength", "fat_targeting", "isochoric_muscle", "isochoric_fat",
                    "isochoric_projection"},
               file,
               "materials.");
    if (const toml::table* f = get_table(*m, "fat", file, "materials.fat"))
      sc.materials.fat = parse_material(*f, sc.materials.fat, file, "materials.fat");
    if (const toml::table* f = get_table(*m, "muscle", file, "materials.muscle"))
      sc.materials.muscle = parse_material(*f, sc.materials.muscle, file, "materials.muscle");
    sc.materials.muscle_strength = read(*m, "materials", "muscle_strength", sc.materials.muscle_strength);
    sc.materials.fat_targeting = read(*m, "materials", "fat_targeting", sc.materials.fat_targeting);
    sc.materials.isochoric_muscle = read(*m, "materials", "isochoric_muscle", sc.materials.isochoric_muscle) != 0.0;
    sc.materials.isochoric_fat = read(*m, "materials", "isochoric_fat", sc.materials.isochoric_fat) != 0.0;
    sc.materials.isochoric_projection =
        scene_parameter("materials", "isochoric_projection")
            .check_name(get_string_or(*m, "isochoric_projection", sc.materials.isochoric_projection, file,
                                      "materials.isochoric_projection"),
                        file, "materials.isochoric_projection");
  }
  validate_material_params(sc.materials.fat, file, "materials.fat");
  validate_material_params(sc.materials.muscle, file, "materials.muscle");

  // weights = "..." (one frame), [[frames]] {name, weights}, or [sequence] (fem/sequence.hpp)
  if ((t.get("weights") != nullptr) + (t.get("frames") != nullptr) + (t.get("sequence") != nullptr) > 1)
    throw InputError(file, "frames", "give one of weights, [[frames]] or [sequence], not several");
  if (const toml::table* q = get_table(t, "sequence", file, "sequence")) {
    const SequenceFrames seq = parse_sequence(*q, path);
    for (std::size_t i = 0; i < seq.weights.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu", i);
      sc.frames.push_back({name, seq.weights[i]});
    }
    sc.sequence = true;
    sc.frame_times = seq.times;
    sc.sequence_info = {{"source", seq.source}, {"fps", seq.fps}, {"frames", seq.weights.size()},
                        {"duration_s", seq.times.back()}, {"notes", seq.notes}};
    for (const auto& n : seq.notes) log::info("sequence: %s", n.c_str());
  } else if (const toml::node* w = t.get("weights")) {
    sc.frames.push_back({"frame_000", parse_frame_weights(*w, file, "weights")});
  } else if (const toml::node* fr = t.get("frames")) {
    const toml::array* a = fr->as_array();
    if (!a || a->empty()) throw InputError(file, "frames", "expected a non-empty array of tables [[frames]]");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string field = "frames[" + std::to_string(i) + "]";
      const toml::table* ft = (*a)[i].as_table();
      if (!ft) throw InputError(file, field, "expected a table {name, weights}");
      check_keys(*ft, {"name", "weights"}, file, field + ".");
      char def[32];
      std::snprintf(def, sizeof def, "frame_%03zu", i);
      HeadFrame f{get_string_or(*ft, "name", def, file, field + ".name"), {}};
      for (char c : f.name)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
          throw InputError(file, field + ".name", "expected letters, digits, '_' or '-' (used in file names)");
      const toml::node* w = ft->get("weights");
      if (!w) throw InputError(file, field + ".weights", "missing");
      f.weights = parse_frame_weights(*w, file, field + ".weights");
      sc.frames.push_back(f);
    }
  } else {
    throw InputError(file, "weights", "missing: give weights = \"jawOpen=0.5, ...\", [[frames]] or [sequence]");
  }

  // effects = [...]
  if (const toml::node* e = t.get("effects")) {
    const toml::array* a = e->as_array();
    if (!a) throw InputError(file, "effects", "expected an array of effect names");
    sc.effects.clear();
    for (const auto& n : *a) {
      if (!n.is_string()) throw InputError(file, "effects", "expected an array of strings");
      sc.effects.push_back(n.value<std::string>().value());
    }
  }
  validate_effect_names(sc.effects, file);  // unknown names fail here, before any work
  for (std::size_t i = 0; i < sc.frames.size(); ++i)  // muscles without jaw: no frame may move the jaw
    check_jaw_weights(sc.effects, sc.frames[i].weights, file,
                      sc.sequence ? "sequence" : t.get("weights") ? "weights" : "frames[" + std::to_string(i) + "].weights",
                      "frame " + sc.frames[i].name);
  parse_effect_tables(t, sc.effects, path, sc.materials);  // [gravity], [paralysis], ... (effects/settings.hpp)
  if (std::find(sc.effects.begin(), sc.effects.end(), "inertia") != sc.effects.end())
    set_inertia_time_step(sc, file);
  if (std::find(sc.effects.begin(), sc.effects.end(), "contact") != sc.effects.end() && !sc.model_options.mouth_cut)
    throw InputError(file, "head.mouth_cut",
                     "effect 'contact' needs the upper and lower lip in different tets: set [head] mouth_cut = true");

  parse_solver_table(t, file, sc.controls, sc.project_psd);  // [solver]
  sc.controls.start = start_mode;
  if (sc.sequence && !head->contains("start")) sc.controls.start = SolveStart::kPrevious;  // frames follow each other
  // [skull]: how the skull wrap is constrained (fem/skull_constraints.hpp).
  if (const toml::table* s = get_table(t, "skull", file, "skull")) {
    check_keys(*s, {"seam_metric", "seam_band", "seam_width", "max_bone_distance", "lip_release"}, file, "skull.");
    const std::string metric = scene_parameter("skull", "seam_metric")
                                   .check_name(get_string_or(*s, "seam_metric", seam_metric_name(sc.skull.seam_metric), file,
                                                             "skull.seam_metric"),
                                               file, "skull.seam_metric");
    sc.skull.seam_metric = metric == "euclidean" ? SeamMetric::kEuclidean : SeamMetric::kWrapEdges;
    sc.skull.seam_band = read(*s, "skull", "seam_band", sc.skull.seam_band);
    sc.skull.seam_width = read(*s, "skull", "seam_width", sc.skull.seam_width);
    sc.skull.max_bone_distance = read(*s, "skull", "max_bone_distance", sc.skull.max_bone_distance);
    if (s->contains("lip_release")) sc.skull.lip_release = read(*s, "skull", "lip_release", kDefaultLipRelease);
  }
  return sc;
}

namespace {

/// The head of a scene: loaded from its folder, or the template (from the cache when fresh).
/// Also points the activation cache at the folder the model lives in.
lhm::HeadModel obtain_head(const HeadScene& sc, Json& info) {
  Timer timer;
  lhm::HeadModel model;
  if (sc.head != "template") {
    model = lhm::load_model(sc.head);
    set_activation_cache_file(std::filesystem::path(sc.head) / activation_file_name(sc.model_options));
    info["source"] = "folder";
  } else {
    bool loaded = false;
    model = closed_template(sc.template_options, sc.cache, "head", &loaded);  // keyed (template_cache.hpp)
    info["source"] = loaded ? "template cache" : "template built";
    set_activation_cache_file(sc.cache.empty() ? std::filesystem::path() : sc.cache / activation_file_name(sc.model_options));
  }
  info["model"] = sc.head;
  info["identity"] = model.identity;
  info["level"] = model.level;
  info["layers"] = model.tets.layers_per_tissue;
  info["nodes"] = model.tets.mesh.num_nodes();
  info["tets"] = model.tets.mesh.num_tets();
  info["skin_vertices"] = model.skin.num_vertices();
  info["seconds"] = timer.seconds();
  return model;
}

/// The Newton tolerances a head scene solves with and where rtol came from: [solver] rtol, the
/// head frames' default (fem/parameters.hpp kHeadFrameRtol), or -snes_rtol, which replaces it.
Json solver_summary(const toml::table& scene, const SolveControls& c) {
  PetscBool command_line = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, "-snes_rtol", &command_line);
  const toml::table* s = scene["solver"].as_table();
  const char* from = command_line ? "-snes_rtol (replaces rtol)"
                     : s && s->get("rtol") ? "[solver] rtol"
                                           : "head-frame default";
  return {{"rtol", c.rtol}, {"rtol_from", from}, {"atol", c.atol}, {"max_newton", c.max_newton},
          {"initial_step", c.initial_step}, {"min_step", c.min_step}};
}

Json nonzero_weights(const std::array<double, 52>& w) {
  Json j = Json::object();
  for (int i = 0; i < 52; ++i)
    if (w[i] != 0.0) j[lhm::arkit_names()[i]] = w[i];
  return j;
}

double percent_change(double now, double rest) { return rest != 0.0 ? 100.0 * (now - rest) / rest : 0.0; }

/// Linear rig's fat-layer volume of every frame: the linear skin displacement (lhm::linear_rig, as
/// the solver's r.linear) extended into the volume by the same harmonic extension as the activation
/// data (mandible moved by the jaw weights). The extension factorises its matrix once per call and
/// solves each displacement with that factor, so the frames go in batches: one Cholesky per
/// kBatch frames instead of one per frame, the same figures (a reported metric, not a solve input).
std::vector<double> linear_fat_volumes(const HeadSolver& solver, const std::vector<HeadFrame>& frames) {
  constexpr std::size_t kBatch = 16;  // frames per factorisation; memory: 2 x #nodes x 3 doubles each
  const lhm::HeadModel& h = solver.head();
  const RowMatX3d& X = h.tets.mesh.V;
  std::vector<double> volumes;
  // The rig's own motion, fitted tightly (the jaw shapes' weight 100, the former fit of every
  // shape): the activation's looser weight 3 for the other shapes leaves a share of the skin's
  // motion to the detail layer, which is no rig figure (it took the demo's rig fat change from
  // -0.23 % to -0.58 %, docs/fem-head.md).
  ActivationOptions tight;
  tight.skin_weight = tight.jaw_skin_weight;
  for (std::size_t b = 0; b < frames.size(); b += kBatch) {
    std::vector<RowMatX3d> skin, skull;
    for (std::size_t i = b; i < std::min(frames.size(), b + kBatch); ++i) {
      skin.push_back(lhm::linear_rig(h, frames[i].weights) - h.skin.V);
      skull.push_back(skull_displacements(h, solver.skull(), frames[i].weights));
    }
    for (const RowMatX3d& u : extend_skin_displacements(h, skin, skull, tight, &solver.skull()))
      volumes.push_back(solver.fat_volume(X + u));
  }
  return volumes;
}

}  // namespace

SampleResult solve_head_frame(HeadSolver& solver, const HeadScene& sc, std::size_t index, const RowMatX3d* previous) {
  const HeadFrame& f = sc.frames[index];
  const bool inertia = std::find(sc.effects.begin(), sc.effects.end(), "inertia") != sc.effects.end();
  const int substeps = inertia && index > 0 ? sc.materials.inertia.substeps : 1;
  return solve_sequence_frame(solver, sc.materials, f.weights, index > 0 ? &sc.frames[index - 1].weights : nullptr,
                              substeps, sc.controls, previous);
}

int run_head_scene(const toml::table& table, const std::filesystem::path& scene_file,
                   const std::filesystem::path& out_dir, MPI_Comm comm) {
  Timer total;
  const HeadScene sc = parse_head_scene(table, scene_file);  // every input error before any work
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::optional<StagedOutput> staged;  // rank 0 writes; a bad --out reaches every rank
  rank0_check(comm, [&] { staged.emplace(out_dir); });
  Json summary;
  summary["kind"] = "head";
  summary["scene"] = scene_file.string();
  Json head_info;
  lhm::HeadModel model = obtain_head(sc, head_info);
  const Json model_options = lhm::apply_model_options(model, sc.model_options);  // keep alive: items() refers into it
  for (const auto& [k, v] : model_options.items()) head_info[k] = v;
  head_info["nodes"] = model.tets.mesh.num_nodes();
  summary["head"] = head_info;

  HeadSolver solver(model, sc.effects, comm, scene_file.string(), sc.skull);
  solver.set_project_psd(sc.project_psd);
  solver.set_skin_detail(sc.skin_detail);
  summary["solver"] = solver_summary(table, sc.controls);
  // What computed the result (as a results file's /meta records it, docs/results-format.md).
  summary["physics_version"] = kPhysicsVersion;
  summary["physics_options"] = physics_options();
  summary["petsc_options"] = petsc_options_in_use();
  log::info("head: %d nodes, %d tets; effects built in %.2f s", model.tets.mesh.num_nodes(),
            model.tets.mesh.num_tets(), solver.build_seconds());

  // Effect "contact": the lip faces whose self-intersections each frame reports (fem/contact.hpp)
  // (also without it with the option -softdeca_lip_intersections, for comparisons). The eyelid
  // faces' crossings (three CGAL self-intersection tests over ~2,100 faces at L3 per frame) only
  // with [contact] eyelids = true or the option -softdeca_eyelid_intersections.
  PetscBool lip_check = PETSC_FALSE, eyelid_check = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, "-softdeca_lip_intersections", &lip_check);
  PetscOptionsHasName(nullptr, nullptr, "-softdeca_eyelid_intersections", &eyelid_check);
  const bool contact_listed = std::find(sc.effects.begin(), sc.effects.end(), "contact") != sc.effects.end();
  const bool contact_on = lip_check || contact_listed;
  const bool eyelids_on = eyelid_check || (contact_listed && sc.materials.contact.eyelids);
  const std::vector<int> lips = contact_on ? contact::lip_faces(model) : std::vector<int>();
  const std::vector<int> lids = eyelids_on ? contact::eyelid_faces(model) : std::vector<int>();  // both eyes
  const double rest_fat = solver.fat_volume(model.tets.mesh.V);
  // The linear rig's fat volume costs a harmonic extension (a Cholesky factorisation per 16
  // frames): only with [head] linear_fat_volume = true, its seconds in summary.json.
  Timer linear_fat_timer;
  const std::vector<double> linear_fat = sc.linear_fat_volume ? linear_fat_volumes(solver, sc.frames) : std::vector<double>();
  const double linear_fat_seconds = sc.linear_fat_volume ? linear_fat_timer.seconds() : 0.0;
  const double rest_skin = enclosed_volume(model.skin);
  Json frames = Json::array();
  bool all_converged = true, all_valid = true;
  bool all_skin_kept = true, all_fat_kept = true;  // |dV_FEM| < |dV_rig| on every frame (skin; fat)
  int newton = 0, cutbacks = 0, load_steps = 0;
  double residual = 0.0, min_det = INFINITY, assembly = 0.0, linear_solve = 0.0, solve_seconds = 0.0;
  std::string reason, first_invalid;
  std::optional<RowMatX3d> previous;  // the last valid frame's nodes (start = "previous")
  // A sequence also goes out as one XDMF time series and one animated glb (written at the end).
  std::optional<XdmfSeries> series;
  std::vector<RowMatX3d> animation;
  if (sc.sequence && rank == 0) series.emplace(model.skin);
  Timer frames_timer;
  for (std::size_t index = 0; index < sc.frames.size(); ++index) {
    const HeadFrame& f = sc.frames[index];
    const bool last = index + 1 == sc.frames.size();
    if (index > 0) {
      const double eta = frames_timer.seconds() / index * (sc.frames.size() - index);
      log::info("frame %s (%zu of %zu): solving; ETA %.0f s", f.name.c_str(), index + 1, sc.frames.size(), eta);
    } else {
      log::info("frame %s (1 of %zu): solving", f.name.c_str(), sc.frames.size());
    }
    const SampleResult r = solve_head_frame(solver, sc, index, previous ? &*previous : nullptr);
    const RowMatX3d X = solver.node_positions();
    std::vector<double> det_F, psi;
    solver.tet_fields(&det_F, &psi);
    Json j;
    j["name"] = f.name;
    j["weights"] = nonzero_weights(f.weights);
    const Json stats = r.stats.to_json();  // keep alive: items() refers into it
    for (const auto& [k, v] : stats.items()) j[k] = v;
    const long long inverted = count_inverted(det_F);
    j["inverted_tets"] = inverted;
    const bool finite = r.skin.allFinite() && X.allFinite();
    if (!finite) j["converged"] = false;
    // One validity rule for every scene kind (state_is_valid): a converged but invalid frame is a failure.
    const bool valid = state_is_valid(j["converged"].get<bool>(), finite, inverted);
    j["valid"] = valid;
    if (!valid) {
      j["invalid_reason"] = invalid_reason(j["converged"].get<bool>(), finite, inverted);
      if (first_invalid.empty()) first_invalid = "frame " + f.name + ": " + j["invalid_reason"].get<std::string>();
    }
    if (j["converged"].get<bool>() && !valid)
      log::warn("frame %s: converged but NOT valid (%lld inverted tets, min det F %.3g)", f.name.c_str(),
                j["inverted_tets"].get<long long>(), r.stats.min_det_F);
    if (contact_on)  // face pairs of the lip surface that intersect (CGAL)
      j["lip_self_intersections"] = {{"skin", contact::count_face_self_intersections(r.skin, model.skin.F, lips)},
                                     {"embedded", contact::count_face_self_intersections(r.embedded, model.skin.F, lips)},
                                     {"linear", contact::count_face_self_intersections(r.linear, model.skin.F, lips)}};
    if (eyelids_on)
      j["eyelid_self_intersections"] = {{"skin", contact::count_face_self_intersections(r.skin, model.skin.F, lids)},
                                        {"embedded", contact::count_face_self_intersections(r.embedded, model.skin.F, lids)},
                                        {"linear", contact::count_face_self_intersections(r.linear, model.skin.F, lids)}};
    j["fat_volume_change_percent"] = percent_change(solver.fat_volume(X), rest_fat);
    if (sc.linear_fat_volume) j["linear_fat_volume_change_percent"] = percent_change(linear_fat[index], rest_fat);
    TriMesh skin = model.skin, lin = model.skin;
    skin.V = r.skin;
    lin.V = r.linear;
    j["skin_volume_change_percent"] = percent_change(enclosed_volume(skin), rest_skin);
    j["linear_skin_volume_change_percent"] = percent_change(enclosed_volume(lin), rest_skin);
    TriMesh embedded = model.skin;  // the FEM skin alone (without the detail layer)
    embedded.V = r.embedded;
    j["embedded_skin_volume_change_percent"] = percent_change(enclosed_volume(embedded), rest_skin);
    // Issue 9 item 3's goal per frame: the FEM changes the volume less than the linear rig
    // (equal only at rest, where both are 0).
    const auto within_rig = [&j](const char* fem, const char* rig) {
      return std::abs(j[fem].get<double>()) <= std::abs(j[rig].get<double>());
    };
    const bool skin_kept = within_rig("skin_volume_change_percent", "linear_skin_volume_change_percent");
    j["skin_volume_within_rig"] = skin_kept;
    all_skin_kept = all_skin_kept && skin_kept;
    if (sc.linear_fat_volume) {
      const bool fat_kept = within_rig("fat_volume_change_percent", "linear_fat_volume_change_percent");
      j["fat_volume_within_rig"] = fat_kept;
      all_fat_kept = all_fat_kept && fat_kept;
    }
    const Eigen::VectorXd disp = (r.skin - model.skin.V).rowwise().norm();
    const Eigen::VectorXd to_lin = (r.skin - r.linear).rowwise().norm();
    const Eigen::VectorXd rest_to_lin = (model.skin.V - r.linear).rowwise().norm();
    j["max_displacement_mm"] = disp.maxCoeff();
    j["mean_distance_to_linear_mm"] = to_lin.mean();
    j["max_distance_to_linear_mm"] = to_lin.maxCoeff();
    j["mean_distance_rest_to_linear_mm"] = rest_to_lin.mean();
    j["rig_share"] = rig_share(model.skin.V, r.skin, r.linear);  // share of the rig's motion reproduced
    j["rig_share_without_detail"] = rig_share(model.skin.V, r.embedded, r.linear);  // the FEM skin alone
    j["skin_detail"] = solver.skin_detail();
    log::info("frame %s: %s%s, %d Newton its, %d cutbacks, min det F %.3g, %.2f s", f.name.c_str(),
              r.stats.snes_reason.c_str(), valid ? "" : " (INVALID)", r.stats.newton_iterations, r.stats.cutbacks, r.stats.min_det_F,
              r.stats.seconds);
    if (rank == 0 && sc.sequence) {
      series->add_frame(sc.frame_times[index], skin.V);
      animation.push_back(skin.V);
    }
    // A sequence writes every frame's skin; its linear rig and tet mesh for the last frame only.
    if (rank == 0 && sc.sequence && !last) write_obj(staged->path("skin_" + f.name + ".obj"), skin);
    if (rank == 0 && (!sc.sequence || last)) {
      write_obj(staged->path("skin_" + f.name + ".obj"), skin);
      write_obj(staged->path("linear_" + f.name + ".obj"), lin);
      TetMesh deformed = model.tets.mesh;
      deformed.V = X;
      std::vector<double> region(model.tets.region.data(), model.tets.region.data() + model.tets.region.size());
      std::vector<double> muscle(model.tets.muscle.data(), model.tets.muscle.data() + model.tets.muscle.size());
      const RowMatX3d U = X - model.tets.mesh.V;
      write_vtu(staged->path("tets_" + f.name + ".vtu"), deformed,
                {{"det_F", 1, det_F}, {"energy_density", 1, psi}, {"region", 1, region}, {"muscle", 1, muscle}},
                {{"displacement", 3, std::vector<double>(U.data(), U.data() + U.size())}});
    }
    if (sc.controls.start == SolveStart::kPrevious) {
      if (valid) previous = X;
      else previous.reset();  // an invalid state is no start for the next frame
    }
    all_converged = all_converged && j["converged"].get<bool>();
    all_valid = all_valid && valid;
    newton += r.stats.newton_iterations;
    cutbacks += r.stats.cutbacks;
    load_steps += r.stats.load_steps;
    residual = std::max(residual, r.stats.residual_norm);
    min_det = std::min(min_det, r.stats.min_det_F);
    assembly += r.stats.assembly_seconds;
    linear_solve += r.stats.linear_solve_seconds;
    solve_seconds += r.stats.seconds;
    reason = r.stats.snes_reason;
    frames.push_back(j);
  }
  // Top level: the whole run (sums / extremes over frames; per-frame figures of the last frame).
  summary["converged"] = all_converged;
  summary["valid"] = all_valid;
  if (!all_valid) summary["invalid_reason"] = first_invalid;
  summary["newton_iterations"] = newton;
  summary["load_steps"] = load_steps;
  summary["cutbacks"] = cutbacks;
  summary["snes_reason"] = reason;
  summary["residual_norm"] = residual;
  summary["min_det_F"] = min_det;
  for (const char* k : {"inverted_tets", "fat_volume_change_percent", "linear_fat_volume_change_percent", "skin_volume_change_percent",
                        "linear_skin_volume_change_percent", "embedded_skin_volume_change_percent", "max_displacement_mm", "mean_distance_to_linear_mm",
                        "max_distance_to_linear_mm", "mean_distance_rest_to_linear_mm", "rig_share",
                        "rig_share_without_detail", "skin_detail"})
    if (frames.back().contains(k)) summary[k] = frames.back()[k];
  summary["skin_volume_within_rig"] = all_skin_kept;  // every frame
  if (sc.linear_fat_volume) summary["fat_volume_within_rig"] = all_fat_kept;
  summary["linear_fat_volume"] = sc.linear_fat_volume;  // [head] linear_fat_volume: the figure above and its cost
  summary["linear_fat_volume_seconds"] = linear_fat_seconds;
  summary["intersection_checks"] = {{"lips", contact_on}, {"eyelids", eyelids_on}};  // per frame, CGAL
  summary["effects"] = solver.report();
  summary["frames"] = frames;
  if (sc.sequence) {
    summary["sequence"] = sc.sequence_info;
    summary["sequence"]["outputs"] = {"skin.xdmf", "skin.h5", "skin_animation.glb"};
    if (rank == 0) {
      series->write(staged->path("skin.h5"), staged->path("skin.xdmf"));
      lhm::write_animation_glb(staged->path("skin_animation.glb"), model.skin, animation, sc.frame_times);
    }
  }
  const double wall = total.seconds();
  summary["solve_seconds"] = solve_seconds;
  summary["wall_seconds"] = wall;
  summary["wall_seconds_split"] = {{"assembly", assembly},
                                   {"linear_solve", linear_solve},
                                   {"other", std::max(0.0, wall - assembly - linear_solve)},
                                   {"head_model", head_info["seconds"]},
                                   {"effects_build", solver.build_seconds()},
                                   {"linear_fat_volume", linear_fat_seconds}};
  if (rank == 0) {
    write_json_atomic(staged->path("summary.json"), summary);
    staged->commit();
  }
  if (all_converged && !all_valid) log::warn("converged, but some frames have inverted tets: exit code 1");
  return all_converged && all_valid ? kExitOk : kExitFailure;
}

}  // namespace softdeca::fem
