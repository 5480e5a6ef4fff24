// Scene kind dispatch, TOML helpers, and the plain-mesh scene (kind = "mesh").
#include "fem/scene.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>
#include <sstream>

#include "core/error.hpp"
#include "core/toml_error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/rank0.hpp"
#include "core/summary.hpp"
#include "fem/head_scene.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/units.hpp"

namespace softdeca::fem {

namespace {
// The scene kinds. Adding one = one line here (its runner lives in its own file).
const std::vector<std::pair<std::string, SceneRunner>>& scene_runners() {
  static const std::vector<std::pair<std::string, SceneRunner>> list = {
      {"mesh", &run_mesh_scene},
      {"head", &run_head_scene},
  };
  return list;
}
}  // namespace

toml::table load_scene(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw InputError(file.string(), "", "scene file does not exist");
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw toml_syntax_error(file.string(), e);
  }
}

std::string scene_kind(const toml::table& scene, const std::filesystem::path& file) {
  const auto* k = scene.get("kind");
  if (!k) return "mesh";
  if (!k->is_string()) throw InputError(file.string(), "kind", "expected a string");
  return k->value<std::string>().value();
}

SceneRunner find_scene_runner(const std::string& kind, const std::filesystem::path& file) {
  std::string known;
  for (const auto& [name, run] : scene_runners()) {
    if (name == kind) return run;
    known += (known.empty() ? "" : ", ") + name;
  }
  throw InputError(file.string(), "kind", "unknown scene kind '" + kind + "' (expected one of: " + known + ")");
}

void check_keys(const toml::table& t, std::initializer_list<const char*> allowed, const std::string& file,
                const std::string& prefix) {
  for (const auto& [key, value] : t) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || key.str() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw InputError(file, prefix + std::string(key.str()), "unknown key (expected one of: " + list + ")");
    }
  }
}

double get_number(const toml::table& t, const std::string& key, double fallback, const std::string& file,
                  const std::string& field) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  std::optional<double> v = n->value<double>();
  if (!v || !(n->is_integer() || n->is_floating_point()))
    throw InputError(file, field, "expected a number");
  if (!std::isfinite(*v)) throw InputError(file, field, "expected a finite number");
  return *v;
}

double param_at(const toml::table& t, const Param& p, double fallback, const std::string& file,
                const std::string& field, double hi_value) {
  const toml::node* n = t.get(p.key);
  if (!n) return fallback;
  double v = 0.0;
  if (p.type == ParamType::kFlag) {
    if (!n->is_boolean()) throw InputError(file, field, "expected true or false");
    v = n->value<bool>().value() ? 1.0 : 0.0;
  } else if (p.type == ParamType::kInteger) {
    if (!n->is_integer()) throw InputError(file, field, "expected an integer (" + p.range_text() + ")");
    v = static_cast<double>(n->value<long long>().value());
  } else {
    if (!(n->is_integer() || n->is_floating_point()))
      throw InputError(file, field, "expected a number (" + p.range_text() + ")");
    v = n->value<double>().value();
  }
  return p.check(v, hi_value, file, field);
}

void parse_solver_table(const toml::table& scene, const std::string& file, SolveControls& c, bool& project_psd) {
  const toml::table* s = get_table(scene, "solver", file, "solver");
  if (!s) return;
  check_keys(*s, {"initial_step", "min_step", "rtol", "atol", "max_newton", "project_psd"}, file, "solver.");
  auto read = [&](const char* key, double fallback, double hi_value = 0.0) {
    return param_at(*s, scene_parameter("solver", key), fallback, file, std::string("solver.") + key, hi_value);
  };
  c.initial_step = read("initial_step", c.initial_step);
  c.min_step = read("min_step", c.min_step, c.initial_step);
  // A default min_step must fit below a given initial_step too.
  scene_parameter("solver", "min_step").check(c.min_step, c.initial_step, file, "solver.min_step");
  c.rtol = read("rtol", c.rtol);
  c.atol = read("atol", c.atol);
  c.max_newton = static_cast<int>(read("max_newton", c.max_newton));
  project_psd = read("project_psd", project_psd ? 1.0 : 0.0) != 0.0;
}

Eigen::Vector3d get_vec3(const toml::table& t, const std::string& key, const std::string& file,
                         const std::string& field) {
  const toml::array* a = t.get_as<toml::array>(key);
  if (!a || a->size() != 3) throw InputError(file, field, "expected an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    std::optional<double> x = (*a)[i].value<double>();
    if (!x || !((*a)[i].is_integer() || (*a)[i].is_floating_point()) || !std::isfinite(*x))
      throw InputError(file, field, "expected an array of 3 finite numbers");
    v[i] = *x;
  }
  return v;
}

MaterialParams parse_material(const toml::table& t, const MaterialParams& defaults, const std::string& file,
                              const std::string& field) {
  check_keys(t, {"model", "youngs_kpa", "poisson", "density"}, file, field + ".");
  MaterialParams p = defaults;
  if (const toml::node* m = t.get("model")) {
    if (!m->is_string()) throw InputError(file, field + ".model", "expected a string");
    p.model = m->value<std::string>().value();
  }
  // Numbers go through the declared ranges (NaN included); validate_material_params checks the model.
  p.youngs_kpa = param_at(t, scene_parameter("MATERIAL", "youngs_kpa"), p.youngs_kpa, file, field + ".youngs_kpa");
  p.poisson = param_at(t, scene_parameter("MATERIAL", "poisson"), p.poisson, file, field + ".poisson");
  p.density = param_at(t, scene_parameter("MATERIAL", "density"), p.density, file, field + ".density");
  validate_material_params(p, file, field);
  return p;
}

// ---------------------------------------------------------------- kind = "mesh"

const toml::table* get_table(const toml::table& t, const char* key, const std::string& file, const std::string& field) {
  const toml::node* n = t.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw InputError(file, field, "expected a table");
  return n->as_table();
}
std::string get_string(const toml::table& t, const char* key, const std::string& file, const std::string& field) {
  const toml::node* n = t.get(key);
  if (!n || !n->is_string()) throw InputError(file, field, "expected a string");
  return n->value<std::string>().value();
}
std::string get_string_or(const toml::table& t, const char* key, const std::string& fallback, const std::string& file,
                          const std::string& field) {
  if (!t.get(key)) return fallback;
  return get_string(t, key, file, field);
}

namespace {
std::string names_of(const std::map<std::string, BoundarySet>& sets) {
  std::string s;
  for (const auto& [k, v] : sets) s += (s.empty() ? "" : ", ") + k;
  return s.empty() ? "none" : s;
}
}  // namespace

SolveControls mesh_scene_controls() {
  SolveControls c;
  c.initial_step = 1.0;
  c.linear_solver = "cg-gamg-plain";
  c.projected_first = true;  // the first exact step from rest failed its CG as indefinite (docs/fem.md)
  return c;
}

MeshScene parse_mesh_scene(const toml::table& t, const std::filesystem::path& path) {
  const std::string file = path.string();
  MeshScene sc;
  sc.file = path;
  check_keys(t, {"kind", "mesh", "material", "materials", "sets", "dirichlet", "traction", "gravity", "solver"}, file, "");

  // Mesh: a file (relative to the scene) or a generated box.
  const toml::table* mesh = get_table(t, "mesh", file, "mesh");
  if (!mesh) throw InputError(file, "mesh", "missing [mesh] table (expected mesh.file or [mesh.box])");
  check_keys(*mesh, {"file", "box"}, file, "mesh.");
  if (mesh->get("file")) {
    std::filesystem::path mf = get_string(*mesh, "file", file, "mesh.file");
    if (mf.is_relative()) mf = path.parent_path() / mf;
    if (!std::filesystem::exists(mf)) throw InputError(file, "mesh.file", "mesh file '" + mf.string() + "' does not exist");
    sc.mesh = read_fem_mesh(mf);
  } else if (const toml::table* box = get_table(*mesh, "box", file, "mesh.box")) {
    check_keys(*box, {"size", "cells", "perturb", "seed"}, file, "mesh.box.");
    const Eigen::Vector3d size = get_vec3(*box, "size", file, "mesh.box.size");
    const Eigen::Vector3d cells = get_vec3(*box, "cells", file, "mesh.box.cells");
    if ((size.array() <= 0).any()) throw InputError(file, "mesh.box.size", "expected 3 positive lengths (mm)");
    if ((cells.array() < 1).any() || (cells.array() > 400).any() || (cells.array() != cells.array().round()).any())
      throw InputError(file, "mesh.box.cells", "expected 3 integers in [1, 400]");
    const double perturb = get_number(*box, "perturb", 0.0, file, "mesh.box.perturb");
    if (perturb < 0 || perturb >= 0.5) throw InputError(file, "mesh.box.perturb", "expected 0 <= perturb < 0.5");
    const double seed = get_number(*box, "seed", 1, file, "mesh.box.seed");
    sc.mesh = box_mesh(size, cells.cast<int>(), perturb, static_cast<unsigned>(seed));
  } else {
    throw InputError(file, "mesh", "expected mesh.file or [mesh.box]");
  }

  // Geometric sets (added to the mesh's named sets).
  if (const toml::table* sets = get_table(t, "sets", file, "sets")) {
    for (const auto& [name, node] : *sets) {
      const std::string field = "sets." + std::string(name.str());
      if (!node.is_table()) throw InputError(file, field, "expected a table {axis, min, max}");
      const toml::table& st = *node.as_table();
      check_keys(st, {"axis", "min", "max"}, file, field + ".");
      const std::string axis = get_string(st, "axis", file, field + ".axis");
      if (axis != "x" && axis != "y" && axis != "z") throw InputError(file, field + ".axis", "expected \"x\", \"y\" or \"z\"");
      const double lo = get_number(st, "min", -INFINITY, file, field + ".min");
      const double hi = get_number(st, "max", INFINITY, file, field + ".max");
      BoundarySet s = select_boundary(sc.mesh.mesh, axis[0] - 'x', lo, hi);
      if (s.nodes.empty()) throw InputError(file, field, "selects no boundary node");
      sc.mesh.sets[std::string(name.str())] = s;
    }
  }

  // Materials: [material] for all regions, [materials.REGION] overrides.
  MaterialParams base;
  if (const toml::table* m = get_table(t, "material", file, "material")) base = parse_material(*m, base, file, "material");
  else validate_material_params(base, file, "material");
  sc.region_materials.assign(sc.mesh.region_names.size(), base);
  if (const toml::table* ms = get_table(t, "materials", file, "materials")) {
    for (const auto& [name, node] : *ms) {
      const std::string field = "materials." + std::string(name.str());
      auto it = std::find(sc.mesh.region_names.begin(), sc.mesh.region_names.end(), std::string(name.str()));
      if (it == sc.mesh.region_names.end()) {
        std::string known;
        for (const auto& r : sc.mesh.region_names) known += (known.empty() ? "" : ", ") + r;
        throw InputError(file, field, "no such region in the mesh (regions: " + known + ")");
      }
      if (!node.is_table()) throw InputError(file, field, "expected a table");
      sc.region_materials[it - sc.mesh.region_names.begin()] = parse_material(*node.as_table(), base, file, field);
    }
  }

  auto find_set = [&](const std::string& name, const std::string& field) -> const BoundarySet& {
    auto it = sc.mesh.sets.find(name);
    if (it == sc.mesh.sets.end())
      throw InputError(file, field, "boundary set '" + name + "' names nothing (sets: " + names_of(sc.mesh.sets) + ")");
    if (it->second.nodes.empty()) throw InputError(file, field, "boundary set '" + name + "' is empty");
    return it->second;
  };
  auto each_table = [&](const char* key, auto&& fn) {
    const toml::node* n = t.get(key);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a) throw InputError(file, key, "expected an array of tables ([[" + std::string(key) + "]])");
    for (size_t i = 0; i < a->size(); ++i) {
      const std::string field = std::string(key) + "[" + std::to_string(i) + "]";
      if (!(*a)[i].is_table()) throw InputError(file, field, "expected a table");
      fn(*(*a)[i].as_table(), field);
    }
  };
  each_table("dirichlet", [&](const toml::table& d, const std::string& field) {
    check_keys(d, {"set", "displacement", "ux", "uy", "uz"}, file, field + ".");
    DirichletSpec spec;
    spec.set = get_string(d, "set", file, field + ".set");
    find_set(spec.set, field + ".set");
    if (d.get("displacement")) {
      spec.displacement = get_vec3(d, "displacement", file, field + ".displacement");
      spec.constrained = {true, true, true};
    }
    const char* comps[3] = {"ux", "uy", "uz"};
    for (int k = 0; k < 3; ++k)
      if (d.get(comps[k])) {
        spec.displacement[k] = get_number(d, comps[k], 0.0, file, field + "." + comps[k]);
        spec.constrained[k] = true;
      }
    if (!spec.constrained[0] && !spec.constrained[1] && !spec.constrained[2])
      throw InputError(file, field, "constrains nothing (expected displacement = [..] or ux/uy/uz)");
    sc.dirichlet.push_back(spec);
  });
  each_table("traction", [&](const toml::table& d, const std::string& field) {
    check_keys(d, {"set", "traction_kpa"}, file, field + ".");
    TractionSpec spec;
    spec.set = get_string(d, "set", file, field + ".set");
    if (find_set(spec.set, field + ".set").faces.rows() == 0)
      throw InputError(file, field + ".set", "boundary set '" + spec.set + "' has no faces (expected a surface set)");
    spec.traction_mpa = units::kKpaToMpa * get_vec3(d, "traction_kpa", file, field + ".traction_kpa");
    sc.tractions.push_back(spec);
  });
  if (const toml::node* g = t.get("gravity")) {
    if (g->is_boolean()) {
      if (g->value<bool>().value()) sc.gravity = {0, -units::kStandardGravity, 0};
    } else if (g->is_table()) {
      check_keys(*g->as_table(), {"acceleration"}, file, "gravity.");
      sc.gravity = get_vec3(*g->as_table(), "acceleration", file, "gravity.acceleration");
    } else {
      throw InputError(file, "gravity", "expected true/false or a table {acceleration = [x, y, z]} (mm/s^2)");
    }
  }
  parse_solver_table(t, file, sc.controls, sc.project_psd);
  return sc;
}

ElasticModel build_model(const MeshScene& sc, ScaledLoads* loads) {
  ElasticModel m;
  m.mesh = sc.mesh.mesh;
  for (size_t r = 0; r < sc.region_materials.size(); ++r)
    m.materials.push_back(make_material(sc.region_materials[r], sc.file.string(), "materials." + sc.mesh.region_names[r]));
  m.tet_material = sc.mesh.region;
  m.project_psd = sc.project_psd;
  const int n = m.num_dofs();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n), f = Eigen::VectorXd::Zero(n);
  for (const auto& d : sc.dirichlet) {
    DirichletSet set{d.set, {}};
    for (int node : sc.mesh.sets.at(d.set).nodes)
      for (int k = 0; k < 3; ++k)
        if (d.constrained[k]) set.dofs.push_back(3 * node + k), u[3 * node + k] = d.displacement[k];
    m.dirichlet.push_back(set);
  }
  for (const auto& tr : sc.tractions) f += traction_forces(m.mesh, sc.mesh.sets.at(tr.set).faces, tr.traction_mpa);
  if (sc.gravity.squaredNorm() > 0) f += gravity_forces(m, sc.gravity);
  m.prescribed_u = Eigen::VectorXd::Zero(n);
  m.external_force = Eigen::VectorXd::Zero(n);
  if (loads) *loads = ScaledLoads{u, f};
  return m;
}

bool state_is_valid(bool converged, bool finite, long long inverted_tets) {
  return converged && finite && inverted_tets == 0;
}

std::string invalid_reason(bool converged, bool finite, long long inverted_tets) {
  if (!converged) return "not converged";
  if (!finite) return "non-finite values";
  if (inverted_tets > 0) return std::to_string(inverted_tets) + " inverted tets (det F <= 0)";
  return "";
}

long long count_inverted(const std::vector<double>& det_F) {
  return std::count_if(det_F.begin(), det_F.end(), [](double d) { return !(d > 0.0); });
}

int run_mesh_scene(const toml::table& table, const std::filesystem::path& scene_file,
                   const std::filesystem::path& out_dir, MPI_Comm comm) {
  const MeshScene sc = parse_mesh_scene(table, scene_file);  // all input errors before any output
  ScaledLoads loads;
  ElasticModel model = build_model(sc, &loads);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // The output folder is checked (and staged) before the solve: a bad --out costs no computation
  // and reaches every rank.
  std::optional<StagedOutput> staged;
  rank0_check(comm, [&] { staged.emplace(out_dir); });
  log::info("simulate: %d nodes, %d tets, %zu Dirichlet sets", model.mesh.num_nodes(), model.mesh.num_tets(),
            model.dirichlet.size());
  NonlinearSolver solver(model, comm);
  // Process CPU seconds of the solve, summed over the ranks (on a shared machine the wall time
  // also counts the waits for a core).
  const std::clock_t cpu0 = std::clock();
  const SolveStats stats = solver.solve(loads, sc.controls);
  double solve_cpu_seconds = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  // Per rank (partition balance): owned nodes, ghost nodes, tets assembled, tets counted, the
  // solve's assembly seconds and process CPU seconds.
  const Assembler& assembler = solver.assembler();
  const double mine[6] = {double(assembler.num_owned_nodes()), double(assembler.num_ghost_nodes()),
                          double(assembler.num_assembled_tets()), double(assembler.num_local_tets()),
                          stats.assembly_seconds, solve_cpu_seconds};
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  std::vector<double> per_rank(6 * ranks);
  MPI_Gather(mine, 6, MPI_DOUBLE, per_rank.data(), 6, MPI_DOUBLE, 0, comm);
  MPI_Allreduce(MPI_IN_PLACE, &solve_cpu_seconds, 1, MPI_DOUBLE, MPI_SUM, comm);
  const Eigen::VectorXd u = solver.assembler().gather(solver.displacement());
  std::vector<double> detF, psi;
  solver.assembler().tet_fields(solver.displacement(), &detF, &psi);
  const auto reactions = solver.assembler().reactions(solver.displacement());
  log::info("simulate: %s after %d Newton iterations, %d load steps, %d cutbacks", stats.snes_reason.c_str(),
            stats.newton_iterations, stats.load_steps, stats.cutbacks);
  // One validity rule for every scene kind (state_is_valid): converged, finite, no inverted tet.
  const bool finite = u.allFinite();
  const bool converged = stats.converged && finite;
  const long long inverted = count_inverted(detF);
  const bool valid = state_is_valid(converged, finite, inverted);
  const std::string why = invalid_reason(converged, finite, inverted);
  if (rank == 0) {
    TetMesh deformed = model.mesh;
    for (int i = 0; i < deformed.num_nodes(); ++i) deformed.V.row(i) += u.segment<3>(3 * i).transpose();
    std::vector<double> region(sc.mesh.region.begin(), sc.mesh.region.end());
    write_vtu(staged->path("deformed.vtu"), deformed,
              {{"det_F", 1, detF}, {"energy_density", 1, psi}, {"region", 1, region}},
              {{"displacement", 3, std::vector<double>(u.data(), u.data() + u.size())}});
    Json j;
    j["kind"] = "mesh";
    j["scene"] = scene_file.string();
    j["nodes"] = model.mesh.num_nodes();
    j["tets"] = model.mesh.num_tets();
    j["ranks"] = [&] { int s = 1; MPI_Comm_size(comm, &s); return s; }();
    const Json sj = stats.to_json();
    for (const auto& [k, v] : sj.items()) j[k] = v;
    j["cpu_seconds"] = solve_cpu_seconds;
    {
      static const char* const kPerRank[6] = {"owned_nodes",    "ghost_nodes",      "assembled_tets",
                                              "counted_tets",   "assembly_seconds", "cpu_seconds"};
      Json pr = Json::object();
      for (int k = 0; k < 6; ++k) {
        Json column = Json::array();
        for (int r = 0; r < ranks; ++r)
          column.push_back(k < 4 ? Json(static_cast<long long>(per_rank[6 * r + k])) : Json(per_rank[6 * r + k]));
        pr[kPerRank[k]] = column;
      }
      j["per_rank"] = pr;
    }
    j["converged"] = converged;
    j["inverted_tets"] = inverted;
    j["valid"] = valid;
    if (!valid) j["invalid_reason"] = why;
    double max_u = 0;
    for (int i = 0; i < model.mesh.num_nodes(); ++i) max_u = std::max(max_u, u.segment<3>(3 * i).norm());
    j["max_displacement_mm"] = max_u;
    Json r = Json::object();
    for (const auto& [name, f] : reactions) r[name] = {f.x(), f.y(), f.z()};
    j["reaction_force_N"] = r;
    write_json_atomic(staged->path("summary.json"), j);
    staged->commit();
  }
  if (converged && !valid) log::warn("simulate: converged, but NOT valid (%s): exit code 1", why.c_str());
  return valid ? kExitOk : kExitFailure;
}

}  // namespace softdeca::fem
