// The optional head effects (src/fem/effects/), unit checks: the gravity potential against finite
// differences on the sphere test head, the scene tables' checks, per-vertex map files. Their
// physics on the template: test_effects_template.cpp.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <set>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "fem/activation.hpp"
#include "fem/assembly.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/effects/settings.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/units.hpp"
#include "sweep/spec.hpp"
#include "lhm/pipeline.hpp"
#include "sphere_head.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

// ---- gravity's potential against finite differences (sphere head, no template needed) ----

TEST(EffectGravity, PotentialMatchesFiniteDifferencesAndTheLumpedWeight) {
  PetscSession petsc;
  const lhm::HeadModel head = test::sphere_head(2, 1);
  ElasticModel model;
  model.mesh = head.tets.mesh;
  HeadProblem p{head, model, MPI_COMM_SELF, {}, {}, {}, {}};
  DirichletSet fixed{"skull", {}};
  for (int n = 0; n < model.mesh.num_nodes(); ++n)
    if (head.tets.node_class[n] != lhm::kFreeNode)
      for (int k = 0; k < 3; ++k) fixed.dofs.push_back(3 * n + k);
  model.dirichlet = {fixed};
  model.prescribed_u = Eigen::VectorXd::Zero(model.num_dofs());
  auto elasticity = make_elasticity_effect();
  auto gravity = make_gravity_effect();
  elasticity->build(p);
  gravity->build(p);
  HeadMaterials mat;
  mat.gravity.acceleration = {3000.0, -500.0, -9810.0};  // any direction
  const std::array<double, 52> w{};
  const SampleSetup setup{mat, w};
  elasticity->begin_sample(p, setup);
  gravity->begin_sample(p, setup);
  gravity->apply(0.7, p);
  ASSERT_EQ(model.external_force.size(), model.num_dofs());
  // Lumped: the nodal forces sum to 0.7 M (g - g_ref), M the soft tissue's mass inside the skin.
  double mass = 0.0;
  const std::vector<double> share = tet_shares_inside(model.mesh, head.skin);
  for (int e = 0; e < model.mesh.num_tets(); ++e) {
    const auto& T = model.mesh.T;
    const double rho = units::tonne_per_mm3_from_kg_per_m3(head.tets.region[e] == lhm::kFat ? mat.fat.density : mat.muscle.density);
    mass += rho * share[static_cast<std::size_t>(e)] * tet_signed_volume(model.mesh.V.row(T(e, 0)), model.mesh.V.row(T(e, 1)), model.mesh.V.row(T(e, 2)),
                                    model.mesh.V.row(T(e, 3)));
  }
  const Eigen::Vector3d dg = Eigen::Vector3d(3000.0, -500.0, -9810.0) - reference_gravity();
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int n = 0; n < model.mesh.num_nodes(); ++n) total += model.external_force.segment<3>(3 * n);
  EXPECT_LT((total - 0.7 * mass * dg).norm(), 1e-12 * (mass * dg.norm()));

  Assembler a(model, MPI_COMM_SELF);
  const int n = model.num_dofs();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-0.2, 0.2);
  Eigen::VectorXd u(n), v(n);
  for (int i = 0; i < n; ++i) u[i] = U(rng), v[i] = U(rng);
  for (int d : fixed.dofs) u[d] = 0.0, v[d] = 0.0;  // constrained: prescribed 0, no variation
  VecHandle x = a.create_vector(), g = a.create_vector(), xp = a.create_vector(), xm = a.create_vector();
  VecHandle gp = a.create_vector(), gm = a.create_vector(), Hv = a.create_vector(), vv = a.create_vector();
  a.scatter(u, x);
  a.scatter(v, vv);
  const double h = 1e-5;
  a.scatter(u + h * v, xp);
  a.scatter(u - h * v, xm);
  double E = 0, Ep = 0, Em = 0;
  ASSERT_TRUE(a.energy(x, &E));
  ASSERT_TRUE(a.energy(xp, &Ep));
  ASSERT_TRUE(a.energy(xm, &Em));
  ASSERT_TRUE(a.gradient(x, g));
  const Eigen::VectorXd grad = a.gather(g);
  const double fd = (Ep - Em) / (2 * h), exact = grad.dot(v);
  EXPECT_NEAR(fd, exact, 1e-6 * std::abs(exact) + 1e-12);
  // The term itself: E(u) with gravity minus E(u) without it is -f . u exactly.
  const Eigen::VectorXd f = model.external_force;
  model.external_force.setZero();
  double E0 = 0;
  ASSERT_TRUE(a.energy(x, &E0));
  EXPECT_NEAR(E - E0, -f.dot(u), 1e-10 * std::abs(f.dot(u)));
  model.external_force = f;
  // Hessian: gravity adds nothing, so H v equals the finite difference of the gradient.
  ASSERT_TRUE(a.gradient(xp, gp));
  ASSERT_TRUE(a.gradient(xm, gm));
  ASSERT_TRUE(a.hessian(x, a.matrix()));
  MatMult(a.matrix(), vv, Hv);
  const Eigen::VectorXd Hfd = (a.gather(gp) - a.gather(gm)) / (2 * h);
  Eigen::VectorXd Hx = a.gather(Hv);
  for (int d : fixed.dofs) Hx[d] = 0.0;
  EXPECT_LT((Hx - Hfd).norm(), 1e-6 * Hfd.norm());
}

// The gravity load counts the tissue inside the skin only (the tets between skin and skin wrap
// are no tissue): on a sphere head whose skin (r = 77 mm, the same icosphere at both levels)
// lies in the outer fat layer, measured independently of the tets (divergence theorem on the
// wraps' and the skin's triangles),
//     |sum_a f_a| = (rho_fat (V_skin - V_muscle_wrap) + rho_muscle (V_muscle_wrap - V_skull_wrap)) |g - g_ref|
// at two resolutions, and per region: the muscle layer wholly inside (exact), the fat layer cut
// by the skin (the share's linear cut per sub-tet: within 0.5 % at level 2, 0.1 % at level 3). Different densities, so a
// layer mix-up shows; the whole shell (every tet whole) is heavier by rho_fat (V_skin_wrap - V_skin).
TEST(EffectGravity, TotalForceIsTheInsideSkinMassTimesTheChangeAtTwoResolutions) {
  PetscSession petsc;
  HeadMaterials mat;
  mat.fat.density = 900.0;
  mat.muscle.density = 1100.0;
  mat.gravity.acceleration = {0.0, 0.0, -2 * units::kStandardGravity};
  const Eigen::Vector3d dg = Eigen::Vector3d(0.0, 0.0, -2 * units::kStandardGravity) - reference_gravity();
  const double rho_fat = units::tonne_per_mm3_from_kg_per_m3(mat.fat.density);
  const double rho_muscle = units::tonne_per_mm3_from_kg_per_m3(mat.muscle.density);
  const std::array<double, 52> w{};
  TriMesh skin = lhm::icosphere(4);
  skin.V *= 77.0;
  const double v_skin = enclosed_volume(skin);
  for (const int level : {2, 3}) {
    lhm::HeadModel head = test::sphere_head(level, 2);
    head.skin = skin;  // the share reads the skin only (no embedding needed)
    ElasticModel model;
    model.mesh = head.tets.mesh;
    HeadProblem p{head, model, MPI_COMM_SELF, {}, {}, {}, {}};
    auto gravity = make_gravity_effect();
    gravity->build(p);
    gravity->begin_sample(p, SampleSetup{mat, w});
    gravity->apply(1.0, p);
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (int n = 0; n < model.mesh.num_nodes(); ++n) total += model.external_force.segment<3>(3 * n);
    const double v_wrap = enclosed_volume(head.skin_wrap), v_muscle = enclosed_volume(head.muscle_wrap),
                 v_skull = enclosed_volume(head.skull_wrap);
    const double fat_mass = rho_fat * (v_skin - v_muscle), muscle_mass = rho_muscle * (v_muscle - v_skull);  // t
    const double inside_mass = fat_mass + muscle_mass;
    const double tol = level == 2 ? 5e-3 : 1e-3;  // the skin's curvature per leaf sub-tet: falls with the level
    EXPECT_LT((total - inside_mass * dg).norm(), tol * fat_mass * dg.norm()) << "level " << level;
    EXPECT_NEAR(total.normalized().dot(dg.normalized()), 1.0, 1e-12);
    const Json r = gravity->report();
    EXPECT_NEAR(r["soft_tissue_mass_kg"].get<double>(), total.norm() / dg.norm() * 1e3, 1e-9 * inside_mass * 1e3);
    EXPECT_NEAR(r["mass_kg_by_region"]["muscle"].get<double>(), muscle_mass * 1e3, 1e-9 * muscle_mass * 1e3);
    EXPECT_NEAR(r["mass_kg_by_region"]["fat"].get<double>(), fat_mass * 1e3, tol * fat_mass * 1e3);
    const double shell_mass = rho_fat * (v_wrap - v_muscle) + muscle_mass;
    EXPECT_NEAR(r["shell_mass_kg"].get<double>(), shell_mass * 1e3, 1e-9 * shell_mass * 1e3);
    EXPECT_GT(shell_mass - inside_mass, 0.5 * rho_fat * (v_wrap - v_skin));  // what the share removes
  }
}

// Inertia's lumped masses count the same tissue as gravity: on a sphere head whose skin (r 77)
// lies inside the outer fat layer, the masses' total is the inside-skin mass gravity reports and
// the enclosed volumes give, per region too; the shares are computed once (gravity's build) and
// inertia's build reuses them.
TEST(EffectInertia, LumpedMassIsTheInsideSkinMassGravityReports) {
  PetscSession petsc;
  HeadMaterials mat;
  mat.fat.density = 900.0;
  mat.muscle.density = 1100.0;
  mat.inertia.time_step = 0.005;
  const std::array<double, 52> w{};
  lhm::HeadModel head = test::sphere_head(2, 2);
  TriMesh skin = lhm::icosphere(4);
  skin.V *= 77.0;
  head.skin = skin;
  ElasticModel model;
  model.mesh = head.tets.mesh;
  HeadProblem p{head, model, MPI_COMM_SELF, {}, {}, {}, {}};
  auto elasticity = make_elasticity_effect();
  auto gravity = make_gravity_effect();
  auto inertia = make_inertia_effect();
  elasticity->build(p);
  gravity->build(p);
  ASSERT_EQ(p.inside_skin_share.size(), static_cast<std::size_t>(model.mesh.num_tets()));
  const double* shares = p.inside_skin_share.data();
  inertia->build(p);
  EXPECT_EQ(p.inside_skin_share.data(), shares);  // not computed again
  const SampleSetup setup{mat, w};
  elasticity->begin_sample(p, setup);  // the materials' densities
  gravity->begin_sample(p, setup);
  inertia->begin_sample(p, setup);
  const Json g = gravity->report(), r = inertia->report();
  const double mass = r["mass_kg"].get<double>();
  EXPECT_NEAR(mass, g["soft_tissue_mass_kg"].get<double>(), 1e-12 * mass);
  EXPECT_NEAR(r["shell_mass_kg"].get<double>(), g["shell_mass_kg"].get<double>(), 1e-12 * mass);
  for (const char* region : {"fat", "muscle"})
    EXPECT_NEAR(r["mass_kg_by_region"][region].get<double>(), g["mass_kg_by_region"][region].get<double>(), 1e-12 * mass);
  EXPECT_NEAR(r["inside_skin_share"].get<double>(), g["inside_skin_share"].get<double>(), 1e-12);
  const double fat = units::tonne_per_mm3_from_kg_per_m3(mat.fat.density) * (enclosed_volume(skin) - enclosed_volume(head.muscle_wrap));
  const double muscle = units::tonne_per_mm3_from_kg_per_m3(mat.muscle.density) *
                        (enclosed_volume(head.muscle_wrap) - enclosed_volume(head.skull_wrap));
  EXPECT_NEAR(mass, (fat + muscle) * 1e3, 5e-3 * fat * 1e3);  // level 2's tolerance (gravity's test)
  EXPECT_LT(r["inside_skin_share"].get<double>(), 0.99);       // the air between skin and wrap is left out
  std::printf("sphere head L2-K2, skin r 77: lumped mass %.5f kg (gravity %.5f kg, volumes %.5f kg), shell %.5f kg\n", mass,
              g["soft_tissue_mass_kg"].get<double>(), (fat + muscle) * 1e3, r["shell_mass_kg"].get<double>());
}

// A tet's share inside a plane-bounded surface is exact: a large box whose top is the plane
// z = 0.3 (12 triangles), tets straddling it with three, one and two corners below; with z's
// barycentric form on each tet the share below is P(b_3 < 0.3), P(b_0 > 0.7), P(b_2 + b_3 < 0.3)
// of a uniform point (Dirichlet(1, 1, 1, 1)).
TEST(EffectGravity, InsideShareOfACutTetIsExactForAPlane) {
  TriMesh box;
  box.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) box.V.row(i) << (i & 1 ? 50.0 : -50.0), (i & 2 ? 50.0 : -50.0), (i & 4 ? 0.3 : -50.0);
  box.F.resize(12, 3);
  box.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  TetMesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;  // three corners below
  m.T.resize(1, 4);
  m.T << 0, 1, 2, 3;
  EXPECT_NEAR(tet_shares_inside(m, box)[0], 1.0 - std::pow(0.7, 3), 1e-10);
  m.V << 0, 0, 0, 1, 0, 1, 0, 1, 1, 0, 0, 1;  // one corner below
  EXPECT_NEAR(tet_shares_inside(m, box)[0], std::pow(0.3, 3), 1e-10);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 1;  // two below, two above: z = b_2 + b_3 ~ Beta(2, 2)
  EXPECT_NEAR(tet_shares_inside(m, box)[0], 3 * 0.3 * 0.3 - 2 * std::pow(0.3, 3), 1e-10);
}

TEST(EffectSettings, NamesAndRangesAreCheckedOnParse) {
  auto parse = [](const std::string& text, std::vector<std::string> effects) {
    HeadMaterials m;
    parse_effect_tables(toml::parse(text), effects, "scene.toml", m);
    return m;
  };
  const std::vector<std::string> all = {"elasticity", "muscles", "gravity", "paralysis", "weight-change", "local-materials"};
  HeadMaterials m = parse("[gravity]\ndirection = [0, 0, -2]\ng = 3\n", all);
  EXPECT_NEAR(m.gravity.acceleration[2], -3 * units::kStandardGravity, 1e-9);
  EXPECT_THROW(parse("[gravity]\ndirection = [0, nan, -1]\n", all), InputError);
  EXPECT_THROW(parse("[gravity]\ndirection = [0, 0, 0]\n", all), InputError);
  EXPECT_THROW(parse("[gravity]\ng = 1\n", {"elasticity"}), InputError);  // effect not listed
  EXPECT_THROW(parse("[paralysis]\nside = \"up\"\n", all), InputError);
  EXPECT_THROW(parse("[paralysis]\nside = \"left\"\nlevel = 1.5\n", all), InputError);
  EXPECT_THROW(parse("[weight_change]\nfat_volume_factor = 2\n", all), InputError);
  EXPECT_THROW(parse("[weight_change]\nregions = { cheeks = 1.2 }\n", all), InputError);
  EXPECT_THROW(parse("[local_materials]\nyoungs = { lips = 0 }\n", all), InputError);
  EXPECT_THROW(parse("[local_materials]\nstrength = { lips = 2 }\n", {"elasticity", "local-materials"}), InputError);
  m = parse("[weight_change]\nfat_volume_factor = 1.2\nregions = { cheek_left = 1.1 }\n", all);
  EXPECT_EQ(m.weight_change.region_factor.at("cheek_left"), 1.1);
  EXPECT_THROW(validate_effect_names({"elasticity", "paralysis"}, "scene"), InputError);  // needs muscles
}

TEST(EffectRegistry, OnlyListedEffectsAreMadeAndTheDefaultListIsUnchanged) {
  const auto fx = make_effects({"elasticity", "gravity", "gravity"}, "scene");
  ASSERT_EQ(fx.size(), 2u);  // duplicates ignored, nothing else built
  EXPECT_EQ(fx[0].first, "elasticity");
  EXPECT_EQ(fx[1].first, "gravity");
  EXPECT_TRUE(fx[1].second->report().contains("seconds"));  // every effect is timed
  EXPECT_EQ(default_effect_names(), (std::vector<std::string>{"elasticity", "muscles", "jaw"}));
}

TEST(EffectSettings, PerVertexMapsReportLineAndColumn) {
  const auto dir = std::filesystem::path(SOFTDECA_BINARY_DIR) / "tests" / "fem" / "effects_maps";
  std::filesystem::create_directories(dir);
  auto write = [&](const char* name, const char* text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  LocalMaterialSettings s;
  read_local_material_maps(write("ok.csv", "youngs_factor,strength_factor\n1,2\n0.5, 1\n"), s);
  ASSERT_TRUE(s.maps);
  EXPECT_EQ(s.maps->youngs, (std::vector<double>{1, 0.5}));
  EXPECT_EQ(s.maps->strength, (std::vector<double>{2, 1}));
  try {
    read_local_material_maps(write("bad.csv", "youngs_factor\n1\nx\n"), s);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 3 column 1");
  }
  EXPECT_THROW(read_local_material_maps(write("col.csv", "stiffness\n1\n"), s), InputError);
  EXPECT_THROW(read_local_material_maps(write("empty.csv", "youngs_factor\n"), s), InputError);
}

}  // namespace

// The sweep spec takes the same tables: every sample carries them, and they enter the spec hash
// and the sample ids only when set (earlier specs keep their hashes).
// A sweep spec's fixed per-vertex map: every sample carries its values, the map's content enters
// the spec hash and every row's id (another map of the same length: other ids; the same text and
// file again, a restart: the same ids), and a map of another length than the skin is an
// InputError naming the file and column (the sweep checks it before writing anything).
TEST(EffectSettings, SweepSpecCarriesAPerVertexMapIntoEveryRowId) {
  const auto dir = std::filesystem::path(SOFTDECA_BINARY_DIR) / "tests" / "fem" / "effects_sweep_maps";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "a.csv") << "youngs_factor,strength_factor\n1,2\n0.5,1\n3,1\n";
  std::ofstream(dir / "b.csv") << "youngs_factor,strength_factor\n1,2\n0.5,1\n3,1.5\n";
  const std::string base = "name = \"t\"\neffects = [\"elasticity\", \"muscles\", \"jaw\", \"local-materials\"]\n"
                           "[identities]\ntemplate = true\n[[expressions]]\nkind = \"neutral\"\n";
  auto spec = [&](const char* map) {
    return sweep::parse_spec_text(base + "[local_materials]\nmap_file = \"" + map + "\"\n", dir / "spec.toml");
  };
  const sweep::SweepSpec a = spec("a.csv"), b = spec("b.csv");
  const auto rows_a = sweep::expand_samples(a), rows_b = sweep::expand_samples(b);
  ASSERT_FALSE(rows_a.empty());
  ASSERT_TRUE(rows_a[0].materials.local_materials.maps);
  EXPECT_EQ(rows_a[0].materials.local_materials.maps->youngs, (std::vector<double>{1, 0.5, 3}));
  EXPECT_EQ(a.canonical["effect_settings"]["local_materials"]["maps"]["rows"].get<int>(), 3);
  EXPECT_NE(a.hash, b.hash);
  EXPECT_NE(rows_a[0].id, rows_b[0].id);
  const sweep::SweepSpec again = spec("a.csv");
  EXPECT_EQ(again.hash, a.hash);
  EXPECT_EQ(sweep::expand_samples(again)[0].id, rows_a[0].id);
  EXPECT_NO_THROW(check_local_material_maps(a.effect_settings.local_materials, 3));
  try {
    check_local_material_maps(a.effect_settings.local_materials, 4);
    FAIL() << "a 3-row map on a 4-vertex skin";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("a.csv"), std::string::npos) << what;
    EXPECT_NE(what.find("youngs_factor"), std::string::npos) << what;
    EXPECT_NE(what.find("expected 4 rows"), std::string::npos) << what;
  }
}

// [materials.local_materials] map_scale: the maps' exponent sampled per row, one column of
// /samples/params ("local_materials.map_scale") that every row runs with; the same spec again
// gives the same rows (a restart reproduces them). Bad input names the file and field: a scale
// without a map, outside [0, 2], or also fixed in [local_materials].
TEST(EffectSettings, SweepSamplesTheMapScalePerRow) {
  const auto dir = std::filesystem::path(SOFTDECA_BINARY_DIR) / "tests" / "fem" / "effects_sweep_maps";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "scale.csv") << "youngs_factor\n1\n0.5\n3\n";
  const std::string base = "name = \"t\"\neffects = [\"elasticity\", \"muscles\", \"jaw\", \"local-materials\"]\n"
                           "[identities]\ntemplate = true\n[[expressions]]\nkind = \"neutral\"\n";
  const std::string sampled = base + "[local_materials]\nmap_file = \"scale.csv\"\n[materials]\ncount = 4\n"
                                     "[materials.local_materials]\nmap_scale = [0.0, 2.0]\n";
  const sweep::SweepSpec a = sweep::parse_spec_text(sampled, dir / "spec.toml");
  ASSERT_EQ(a.materials.params.size(), 9u);
  EXPECT_EQ(a.materials.params[8].name, "local_materials.map_scale");
  const auto rows = sweep::expand_samples(a), again = sweep::expand_samples(sweep::parse_spec_text(sampled, dir / "spec.toml"));
  ASSERT_EQ(rows.size(), 4u);
  std::set<double> scales;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].materials.local_materials.map_scale, rows[i].params[8]);
    EXPECT_GE(rows[i].params[8], 0.0);
    EXPECT_LE(rows[i].params[8], 2.0);
    EXPECT_EQ(rows[i].id, again[i].id);
    EXPECT_EQ(rows[i].params, again[i].params);
    scales.insert(rows[i].params[8]);
  }
  EXPECT_EQ(scales.size(), 4u);
  const auto field = [&](const std::string& text) {
    try {
      sweep::parse_spec_text(text, dir / "spec.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(field(base + "[materials.local_materials]\nmap_scale = [0.0, 2.0]\n").find("materials.local_materials.map_scale"),
            std::string::npos);  // no map to scale
  EXPECT_NE(field(base + "[local_materials]\nmap_file = \"scale.csv\"\n[materials.local_materials]\nmap_scale = [0.0, 3.0]\n")
                .find("materials.local_materials.map_scale"),
            std::string::npos);  // beyond 2
  EXPECT_NE(field(base + "[local_materials]\nmap_file = \"scale.csv\"\nmap_scale = 0.5\n[materials.local_materials]\n"
                         "map_scale = [0.0, 1.0]\n")
                .find("also set in [local_materials] map_scale"),
            std::string::npos);
  // A scene: a fixed map_scale needs the map, and its range is checked.
  HeadMaterials m;
  const std::vector<std::string> fx = {"elasticity", "local-materials"};
  EXPECT_THROW(parse_effect_tables(toml::parse("[local_materials]\nmap_scale = 0.5\n"), fx, dir / "scene.toml", m),
               InputError);
  EXPECT_THROW(parse_effect_tables(toml::parse("[local_materials]\nmap_file = \"scale.csv\"\nmap_scale = -1\n"), fx,
                                   dir / "scene.toml", m),
               InputError);
  parse_effect_tables(toml::parse("[local_materials]\nmap_file = \"scale.csv\"\nmap_scale = 0.5\n"), fx, dir / "scene.toml", m);
  EXPECT_EQ(m.local_materials.map_scale, 0.5);
}

TEST(EffectSettings, SweepSpecCarriesTheSettingsIntoEverySample) {
  const std::string base = "name = \"t\"\neffects = [\"elasticity\", \"weight-change\", \"gravity\"]\n"
                           "[identities]\ntemplate = true\n[[expressions]]\nkind = \"neutral\"\n";
  const sweep::SweepSpec plain = sweep::parse_spec_text(base, "spec.toml");
  const sweep::SweepSpec grown = sweep::parse_spec_text(
      base + "[weight_change]\nfat_volume_factor = 1.2\n[gravity]\ndirection = [0, 0, -1]\n", "spec.toml");
  EXPECT_FALSE(plain.canonical.contains("effect_settings"));
  EXPECT_EQ(grown.canonical["effect_settings"]["weight_change"]["fat_volume_factor"].get<double>(), 1.2);
  EXPECT_NE(plain.hash, grown.hash);
  const auto samples = sweep::expand_samples(grown);
  ASSERT_FALSE(samples.empty());
  EXPECT_EQ(samples[0].materials.weight_change.fat_volume_factor, 1.2);
  EXPECT_NEAR(samples[0].materials.gravity.acceleration[2], -units::kStandardGravity, 1e-9);
  EXPECT_NE(samples[0].id, sweep::expand_samples(plain)[0].id);
  // Re-parsing the same text (a restart) gives the same hash and ids.
  const sweep::SweepSpec again = sweep::parse_spec_text(grown.text, "spec.toml");
  EXPECT_EQ(again.hash, grown.hash);
  EXPECT_EQ(sweep::expand_samples(again)[0].id, samples[0].id);
  EXPECT_THROW(sweep::parse_spec_text(base + "[weight_change]\nfat_volume_factor = 0.5\n", "spec.toml"), InputError);
}
