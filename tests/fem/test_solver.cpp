// Verification of the assembled solver: rest state, patch test, uniaxial stretch against the
// analytic homogeneous solution, independence of the linear solver, P1 mesh convergence.
#include <gtest/gtest.h>
#include <petscsys.h>

#include <cmath>

#include "fem/nonlinear_solver.hpp"
#include "fem/units.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

// Options for one solve; restored afterwards.
struct ScopedOptions {
  explicit ScopedOptions(const std::string& opts) {
    PetscOptionsCreate(&db);
    PetscOptionsPush(db);
    PetscOptionsInsertString(nullptr, opts.c_str());
  }
  ~ScopedOptions() {
    PetscOptionsPop();
    PetscOptionsDestroy(&db);
  }
  PetscOptions db = nullptr;
};

SolveControls tight() {
  SolveControls c;
  c.initial_step = 1.0;
  c.rtol = 1e-12;
  c.atol = 1e-13;
  return c;
}

}  // namespace

TEST(Solver, RestStateHasZeroResidualAndDisplacement) {
  for (const auto& name : material_names()) {
    FemMesh fm = box_mesh({2, 1, 1}, {4, 2, 2}, 0.2, 5);
    ElasticModel model = test::model_of(fm, test::material(name, 10.0, 0.45));
    test::constrain(model, fm, "xmin", -1);
    NonlinearSolver solver(model, PETSC_COMM_WORLD);
    const VecHandle g = solver.assembler().create_vector();
    ASSERT_TRUE(solver.assembler().gradient(solver.displacement(), g));
    PetscReal norm = 1;
    VecNorm(g, NORM_2, &norm);
    EXPECT_LT(norm, 1e-14) << name;
    const SolveStats st = solver.solve(ScaledLoads{Eigen::VectorXd::Zero(model.num_dofs()), {}}, tight());
    EXPECT_TRUE(st.converged);
    EXPECT_LT(solver.assembler().gather(solver.displacement()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(st.min_det_F, 1.0, 1e-14);
  }
}

TEST(Solver, PatchTestReproducesAffineDeformation) {
  // u = (G - I) X + b on the whole boundary of an unstructured mesh => the same inside.
  Mat3 G;
  G << 1.10, 0.05, -0.02, 0.03, 0.95, 0.04, -0.01, 0.02, 1.05;
  const Eigen::Vector3d b(0.1, -0.2, 0.05);
  for (const auto& name : material_names()) {
    FemMesh fm = box_mesh({1, 1, 1}, {4, 4, 4}, 0.3, 9);
    ElasticModel model = test::model_of(fm, test::material(name, 10.0, 0.4));
    Eigen::VectorXd u_exact(model.num_dofs());
    for (int n = 0; n < fm.mesh.num_nodes(); ++n)
      u_exact.segment<3>(3 * n) = (G - Mat3::Identity()) * fm.mesh.V.row(n).transpose() + b;
    for (const char* s : {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"}) test::constrain(model, fm, s, -1);
    NonlinearSolver solver(model, PETSC_COMM_WORLD);
    const SolveStats st = solver.solve(ScaledLoads{u_exact, {}}, tight());
    ASSERT_TRUE(st.converged) << st.snes_reason;
    const Eigen::VectorXd u = solver.assembler().gather(solver.displacement());
    EXPECT_LT((u - u_exact).cwiseAbs().maxCoeff(), 1e-10 * u_exact.cwiseAbs().maxCoeff()) << name;
    std::vector<double> detF;
    solver.assembler().tet_fields(solver.displacement(), &detF, nullptr);
    for (double d : detF) ASSERT_NEAR(d, G.determinant(), 1e-10);
  }
}

namespace {
// Lateral stretch t of uniaxial stretch l: P_yy(diag(l, t, t)) = 0, by bisection then Newton.
double lateral_stretch(const Material& m, double l) {
  auto Pyy = [&](double t) { return m.stress(Eigen::Vector3d(l, t, t).asDiagonal())(1, 1); };
  double lo = 0.2, hi = 2.0;
  EXPECT_LT(Pyy(lo) * Pyy(hi), 0.0);
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (Pyy(lo) * Pyy(mid) <= 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

TEST(Solver, UniaxialStretchMatchesAnalyticSolution) {
  for (const auto& name : material_names())
    for (double l : {1.3, 0.8}) {
      SCOPED_TRACE(name + " stretch " + std::to_string(l));
      const double L = 2.0;
      FemMesh fm = box_mesh({L, L, L}, {3, 3, 3}, 0.25, 4);
      auto mat = test::material(name, 20.0, 0.35);
      ElasticModel model = test::model_of(fm, mat);
      // Symmetry planes x=0, y=0, z=0; x = L pulled to l L.
      test::constrain(model, fm, "xmin", 0);
      test::constrain(model, fm, "ymin", 1);
      test::constrain(model, fm, "zmin", 2);
      test::constrain(model, fm, "xmax", 0);
      Eigen::VectorXd u_bc = Eigen::VectorXd::Zero(model.num_dofs());
      for (int n : fm.sets.at("xmax").nodes) u_bc[3 * n] = (l - 1.0) * L;
      NonlinearSolver solver(model, PETSC_COMM_WORLD);
      SolveControls c = tight();
      c.initial_step = 0.5;
      const SolveStats st = solver.solve(ScaledLoads{u_bc, {}}, c);
      ASSERT_TRUE(st.converged) << st.snes_reason;
      const double t = lateral_stretch(*mat, l);
      const Eigen::VectorXd u = solver.assembler().gather(solver.displacement());
      const Eigen::Vector3d stretch(l, t, t);
      double err = 0, scale = 0;
      for (int n = 0; n < fm.mesh.num_nodes(); ++n) {
        const Eigen::Vector3d X = fm.mesh.V.row(n).transpose();
        const Eigen::Vector3d ue = (stretch.array() - 1.0).matrix().cwiseProduct(X);
        err = std::max(err, (u.segment<3>(3 * n) - ue).cwiseAbs().maxCoeff());
        scale = std::max(scale, ue.cwiseAbs().maxCoeff());
      }
      EXPECT_LT(err / scale, 1e-8);
      // Reaction on x = L: P_xx times the reference area L^2 (the support pulls in +x for l > 1).
      const double Pxx = mat->stress(stretch.asDiagonal())(0, 0);
      const auto R = solver.assembler().reactions(solver.displacement());
      EXPECT_NEAR(R.at("xmax").x(), Pxx * L * L, 1e-8 * std::abs(Pxx * L * L));
      EXPECT_NEAR(R.at("xmin").x(), -Pxx * L * L, 1e-8 * std::abs(Pxx * L * L));
    }
}

namespace {
// Bar [0, 2L] x [0, L] x [0, L] on symmetry planes x=0, y=0, z=0, pulled along +x by its weight
// (a smooth, non-homogeneous large-strain solution). Returns the displacement.
Eigen::VectorXd hanging_bar(int n, const std::string& options, SolveStats* stats = nullptr,
                            MPI_Comm comm = PETSC_COMM_WORLD) {
  ScopedOptions scoped(options);
  const double L = 10.0;
  FemMesh fm = box_mesh({2 * L, L, L}, {2 * n, n, n});
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 1.0, 0.3, 1000.0));
  test::constrain(model, fm, "xmin", 0);
  test::constrain(model, fm, "ymin", 1);
  test::constrain(model, fm, "zmin", 2);
  const Eigen::VectorXd f = gravity_forces(model, {2.0 * units::kStandardGravity, 0, 0});
  NonlinearSolver solver(model, comm);
  SolveControls c = tight();
  c.rtol = 1e-10;
  c.initial_step = 0.5;
  const SolveStats st = solver.solve(ScaledLoads{Eigen::VectorXd::Zero(model.num_dofs()), f}, c);
  EXPECT_TRUE(st.converged) << st.snes_reason;
  std::printf("hanging bar n=%d: %s, %d Newton its, %d steps, %d cutbacks, |g| %.3e, min det F %.3f\n", n,
              st.snes_reason.c_str(), st.newton_iterations, st.load_steps, st.cutbacks, st.residual_norm, st.min_det_F);
  if (stats) *stats = st;
  return solver.assembler().gather(solver.displacement());
}

// Freudenthal P1 interpolant of a box-mesh field (cells n along y) at point p of [0,2L]x[0,L]^2.
Eigen::Vector3d interpolate(const Eigen::VectorXd& u, int n, double L, const Eigen::Vector3d& p) {
  const Eigen::Vector3i cells(2 * n, n, n);
  const double h = L / n;
  const int nx = cells.x() + 1, ny = cells.y() + 1;
  int c[3];
  double xi[3];
  for (int a = 0; a < 3; ++a) {
    c[a] = std::min(cells[a] - 1, std::max(0, static_cast<int>(std::floor(p[a] / h))));
    xi[a] = p[a] / h - c[a];
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return xi[a] > xi[b]; });
  auto id = [&](const int* q) { return q[0] + nx * (q[1] + ny * q[2]); };
  int q[3] = {c[0], c[1], c[2]};
  Eigen::Vector3d r = (1.0 - xi[order[0]]) * u.segment<3>(3 * id(q));
  for (int s = 0; s < 3; ++s) {
    q[order[s]]++;
    const double w = (s < 2 ? xi[order[s]] - xi[order[s + 1]] : xi[order[2]]);
    r += w * u.segment<3>(3 * id(q));
  }
  return r;
}
}  // namespace

TEST(Solver, IndependentOfLinearSolver) {
  const Eigen::VectorXd direct = hanging_bar(3, "-ksp_type preonly -pc_type lu");
  const Eigen::VectorXd gamg = hanging_bar(3, "-ksp_type cg -pc_type gamg -ksp_rtol 1e-10");
  EXPECT_LT((direct - gamg).cwiseAbs().maxCoeff(), 1e-8 * direct.cwiseAbs().maxCoeff());
}

TEST(Solver, MeshConvergenceIsSecondOrderInL2) {
  // L2 error of u_h against a fine reference (cells 16 along y) by nodal quadrature on the
  // reference mesh, for n = 2, 4, 8: P1 gives rate ~2.
  const double L = 10.0;
  const int nref = 16;
  const Eigen::VectorXd uref = hanging_bar(nref, "");
  const FemMesh ref = box_mesh({2 * L, L, L}, {2 * nref, nref, nref});
  Eigen::VectorXd lumped = Eigen::VectorXd::Zero(ref.mesh.num_nodes());
  for (int t = 0; t < ref.mesh.num_tets(); ++t) {
    const double V = tet_signed_volume(ref.mesh.V.row(ref.mesh.T(t, 0)), ref.mesh.V.row(ref.mesh.T(t, 1)),
                                       ref.mesh.V.row(ref.mesh.T(t, 2)), ref.mesh.V.row(ref.mesh.T(t, 3)));
    for (int a = 0; a < 4; ++a) lumped[ref.mesh.T(t, a)] += V / 4;
  }
  std::vector<double> err;
  for (int n : {2, 4, 8}) {
    const Eigen::VectorXd uh = hanging_bar(n, "");
    double e2 = 0;
    for (int i = 0; i < ref.mesh.num_nodes(); ++i)
      e2 += lumped[i] * (interpolate(uh, n, L, ref.mesh.V.row(i).transpose()) - uref.segment<3>(3 * i)).squaredNorm();
    err.push_back(std::sqrt(e2));
  }
  const double rate1 = std::log2(err[0] / err[1]), rate2 = std::log2(err[1] / err[2]);
  std::printf("L2 errors %.4e %.4e %.4e, rates %.3f %.3f (max |u| %.3f mm)\n", err[0], err[1], err[2], rate1,
              rate2, uref.cwiseAbs().maxCoeff());
  // n = 2 is pre-asymptotic; the last rate is biased up (~+0.3) as the reference is only 2x finer.
  EXPECT_GT(rate1, 1.5);
  EXPECT_GT(rate2, 1.8);
  EXPECT_LT(rate2, 2.5);
}

TEST(Assembly, HessianMatchesFiniteDifferenceOfGradientOnBothPaths) {
  // First hessian() call inserts with MatSetValues, later ones use the CSR fast path: both must
  // equal the directional finite difference of the assembled gradient (free DOFs).
  FemMesh fm = box_mesh({2, 1, 1}, {3, 2, 2}, 0.25, 8);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 100.0, 0.4));
  test::constrain(model, fm, "xmin", -1);
  test::constrain(model, fm, "xmax", 1);
  Assembler a(model, PETSC_COMM_WORLD);
  VecHandle u = a.create_vector(), v = a.create_vector(), up = a.create_vector(), um = a.create_vector();
  VecHandle gp = a.create_vector(), gm = a.create_vector(), Hv = a.create_vector();
  PetscRandom rnd;
  PetscRandomCreate(PETSC_COMM_WORLD, &rnd);
  PetscRandomSetInterval(rnd, -0.1, 0.1);
  VecSetRandom(u, rnd);
  VecSetRandom(v, rnd);
  const double h = 1e-6;
  VecWAXPY(up, h, v, u);
  VecWAXPY(um, -h, v, u);
  ASSERT_TRUE(a.gradient(up, gp));
  ASSERT_TRUE(a.gradient(um, gm));
  VecAXPY(gp, -1.0, gm);
  VecScale(gp, 1.0 / (2 * h));  // finite-difference H v (0 at constrained rows)
  PetscReal ref = 0;
  VecNorm(gp, NORM_2, &ref);
  // Zero v at constrained DOFs: H has identity there, the gradient difference 0.
  VecHandle mask = a.create_vector();
  a.gradient(up, mask);  // any vector; build the mask from apply_dirichlet instead:
  VecSet(mask, 1.0);
  model.prescribed_u = Eigen::VectorXd::Zero(model.num_dofs());
  a.apply_dirichlet(mask);  // constrained entries -> 0
  VecPointwiseMult(v, v, mask);
  for (int pass = 0; pass < 2; ++pass) {
    ASSERT_TRUE(a.hessian(u, a.matrix()));
    MatMult(a.matrix(), v, Hv);
    VecAXPY(Hv, -1.0, gp);
    PetscReal err = 0;
    VecNorm(Hv, NORM_2, &err);
    EXPECT_LT(err / ref, 1e-6) << "pass " << pass;
  }
  PetscRandomDestroy(&rnd);
}

// Results record the options that change a sample's physics (/meta/physics_options): only those
// of the list, only where set away from their default, values normalised.
TEST(PhysicsOptions, ListsOnlyResultChangingOptionsSetAwayFromTheirDefault) {
  {
    ScopedOptions none("");
    EXPECT_EQ(physics_options(), "");
  }
  {
    ScopedOptions defaults("-snes_rtol 1e-3 -softdeca_partial_relax 0 -softdeca_target_blend extension "
                           "-softdeca_target_inside_skin 0");
    EXPECT_EQ(physics_options(), "");
    EXPECT_NE(petsc_options_in_use().find("-snes_rtol 1e-3"), std::string::npos) << petsc_options_in_use();
  }
  {
    ScopedOptions flag("-softdeca_target_inside_skin -softdeca_target_blend sum");
    EXPECT_EQ(physics_options(), "-softdeca_target_blend sum -softdeca_target_inside_skin 1");
  }
  {
    ScopedOptions spelled("-softdeca_target_inside_skin true");
    EXPECT_EQ(physics_options(), "-softdeca_target_inside_skin 1");
  }
  {
    ScopedOptions numbers("-softdeca_activation_skin_weight 3 -softdeca_activation_jaw_skin_weight 5e-1");
    EXPECT_EQ(physics_options(), "-softdeca_activation_jaw_skin_weight 0.5");
  }
  {
    ScopedOptions former("-softdeca_activation_skin_weight 1e2");
    EXPECT_EQ(physics_options(), "-softdeca_activation_skin_weight 100");
  }
  {
    ScopedOptions barrier("-softdeca_inversion_barrier 5e-2");
    EXPECT_EQ(physics_options(), "-softdeca_inversion_barrier 0.05");
  }
  {
    ScopedOptions stiffer("-softdeca_inversion_barrier 5e-2 -softdeca_inversion_barrier_stiffness 1e3");
    EXPECT_EQ(physics_options(), "-softdeca_inversion_barrier 0.05 -softdeca_inversion_barrier_stiffness 1000");
  }
  {
    // Without the barrier its stiffness acts on nothing: not a different physics.
    ScopedOptions barrier_off("-softdeca_inversion_barrier_stiffness 1e3");
    EXPECT_EQ(physics_options(), "");
  }
}
