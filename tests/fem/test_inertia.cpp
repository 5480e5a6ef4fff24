// Effect "inertia" and fem/time_integration: the assembler's lumped mass term and the
// stiffness-proportional damping term against finite differences (both Hessian paths), the
// lumped masses, and the integrators on a small cantilever in free vibration (released from a
// static deflection): undamped energy does not grow, damping (mass- and stiffness-proportional,
// every scheme) and implicit Euler dissipate, the error at a fixed time falls with h at each
// scheme's order.
#include <gtest/gtest.h>
#include <petscsys.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "fem/effects/settings.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/time_integration.hpp"
#include "fem/units.hpp"
#include "sweep/spec.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

/// Default tolerances; sparse Cholesky: every Newton step exact (2-3 per time step on the bar).
SolveControls step_controls() {
  SolveControls c;
  c.linear_solver = "cholmod";
  return c;
}

/// Finite-difference probe of a model's energy: a random state u and direction v (zero on the
/// constrained DOFs), the assembler at u and u +- h v, E(u) and the checks
///   (E(u + h v) - E(u - h v)) / 2h = g(u) . v,   (g(u + h v) - g(u - h v)) / 2h = H(u) v
/// (the Hessian twice: the first call inserts with MatSetValues, the next takes the CSR fast path).
struct FdProbe {
  FdProbe(ElasticModel& model, std::mt19937& rng) : a(model, PETSC_COMM_SELF) {
    const int n = model.num_dofs();
    std::uniform_real_distribution<double> U(-0.1, 0.1);
    u.resize(n);
    v.resize(n);
    for (int d = 0; d < n; ++d) u[d] = U(rng), v[d] = U(rng);
    fixed.assign(n, 0);
    for (const auto& s : model.dirichlet)
      for (int d : s.dofs) fixed[d] = 1, u[d] = 0.0, v[d] = 0.0;
    x = a.create_vector(), xp = a.create_vector(), xm = a.create_vector(), vv = a.create_vector();
    g = a.create_vector(), gp = a.create_vector(), gm = a.create_vector(), Hv = a.create_vector();
    a.scatter(u, x);
    a.scatter(u + h * v, xp);
    a.scatter(u - h * v, xm);
    a.scatter(v, vv);
  }
  void expect_gradient_matches() {
    double Ep = 0, Em = 0;
    ASSERT_TRUE(a.energy(x, &E) && a.energy(xp, &Ep) && a.energy(xm, &Em));
    ASSERT_TRUE(a.gradient(x, g));
    const double fd = (Ep - Em) / (2 * h), exact = a.gather(g).dot(v);
    EXPECT_NEAR(fd, exact, 1e-6 * std::abs(exact));
  }
  /// The energy at x with the term under test switched off by `off`, then back on by `on`.
  double energy_without(const std::function<void()>& off, const std::function<void()>& on) {
    off();
    double E_rest_of_it = 0;
    const bool ok = a.energy(x, &E_rest_of_it);
    on();
    EXPECT_TRUE(ok);
    return E_rest_of_it;
  }
  void expect_hessian_matches() {
    ASSERT_TRUE(a.gradient(xp, gp) && a.gradient(xm, gm));
    const Eigen::VectorXd Hfd = (a.gather(gp) - a.gather(gm)) / (2 * h);
    for (int pass = 0; pass < 2; ++pass) {
      ASSERT_TRUE(a.hessian(x, a.matrix()));
      MatMult(a.matrix(), vv, Hv);
      Eigen::VectorXd Hx = a.gather(Hv);
      for (Eigen::Index d = 0; d < Hx.size(); ++d)
        if (fixed[d]) Hx[d] = 0.0;
      EXPECT_LT((Hx - Hfd).norm(), 1e-6 * Hfd.norm()) << "pass " << pass;
    }
  }
  const double h = 1e-6;
  Eigen::VectorXd u, v;
  std::vector<char> fixed;
  Assembler a;
  VecHandle x, xp, xm, vv, g, gp, gm, Hv;
  double E = 0;
};

// ---- the assembler's lumped mass term ----------------------------------------------------

TEST(InertiaTerm, EnergyGradientAndHessianMatchFiniteDifferencesOnBothPaths) {
  FemMesh fm = box_mesh({2, 1, 1}, {3, 2, 2}, 0.25, 8);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 100.0, 0.4));
  test::constrain(model, fm, "xmin", -1);
  test::constrain(model, fm, "xmax", 1);
  const int n = model.num_dofs(), N = model.mesh.num_nodes();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-0.1, 0.1), Q(0.5, 2.0);
  model.inertia_weight.resize(N);
  model.inertia_target.resize(n);
  for (int a = 0; a < N; ++a) model.inertia_weight[a] = Q(rng);
  for (int d = 0; d < n; ++d) model.inertia_target[d] = U(rng);
  FdProbe p(model, rng);
  p.expect_gradient_matches();

  // The term itself: 1/2 sum over free DOFs of q_a (u - ubar)^2, exactly.
  double term = 0.0;
  for (int d = 0; d < n; ++d)
    if (!p.fixed[d]) term += 0.5 * model.inertia_weight[d / 3] * std::pow(p.u[d] - model.inertia_target[d], 2);
  const Eigen::VectorXd q = model.inertia_weight;
  EXPECT_NEAR(p.E - p.energy_without([&] { model.inertia_weight.resize(0); }, [&] { model.inertia_weight = q; }), term,
              1e-12 * term);

  p.expect_hessian_matches();
  // Wrong sizes are a programming error, not a silent no-op.
  model.inertia_target.resize(3);
  EXPECT_THROW(p.a.energy(p.x, &p.E), std::invalid_argument);
}

TEST(StiffnessDampingTerm, EnergyGradientAndHessianMatchFiniteDifferencesOnBothPaths) {
  FemMesh fm = box_mesh({2, 1, 1}, {3, 2, 2}, 0.25, 8);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 100.0, 0.4));
  test::constrain(model, fm, "xmin", -1);
  test::constrain(model, fm, "xmax", 1);
  const int n = model.num_dofs();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> U(-0.1, 0.1);
  model.damping_matrix = rest_stiffness_matrices(model);
  model.damping_weight = 0.7;
  model.damping_target.resize(n);
  for (int d = 0; d < n; ++d) model.damping_target[d] = U(rng);
  FdProbe p(model, rng);
  p.expect_gradient_matches();

  // The term itself: 1/2 w (u - uv)^T K_0 (u - uv), K_0 assembled here from the element matrices
  // (constrained DOFs at their values: the term couples them as the elastic energy does).
  const Eigen::VectorXd d = p.u - model.damping_target;
  double term = 0.0;
  for (int t = 0; t < model.mesh.num_tets(); ++t) {
    Vec12 de;
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 3; ++k) de[3 * c + k] = d[3 * model.mesh.T(t, c) + k];
    term += 0.5 * model.damping_weight * de.dot(model.damping_matrix[t] * de);
  }
  EXPECT_GT(term, 0.0);  // K_0 is PSD and d has non-rigid parts
  EXPECT_NEAR(p.E - p.energy_without([&] { model.damping_weight = 0.0; }, [&] { model.damping_weight = 0.7; }), term,
              1e-10 * term);

  // K_0 at rest: symmetric, PSD, rigid translations in its null space.
  for (const Mat12& K : model.damping_matrix) {
    EXPECT_LT((K - K.transpose()).norm(), 1e-12 * K.norm());
    Vec12 shift;
    for (int c = 0; c < 4; ++c) shift.segment<3>(3 * c) = Eigen::Vector3d(1, -2, 0.5);
    EXPECT_LT((K * shift).norm(), 1e-9 * K.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat12>(K).eigenvalues().minCoeff(), -1e-9 * K.norm());
  }

  p.expect_hessian_matches();
  model.damping_target.resize(3);
  EXPECT_THROW(p.a.energy(p.x, &p.E), std::invalid_argument);
}

TEST(InertiaTerm, LumpedMassesSumToTheBodysMass) {
  FemMesh fm = box_mesh({40, 10, 10}, {4, 1, 1}, 0.2, 3);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 100.0, 0.4, 1060.0));
  const Eigen::VectorXd m = lumped_node_masses(model);
  EXPECT_NEAR(m.sum(), units::tonne_per_mm3_from_kg_per_m3(1060.0) * 4000.0, 1e-9 * m.sum());  // t
  EXPECT_GT(m.minCoeff(), 0.0);
}

// ---- free vibration of a cantilever --------------------------------------------------------

/// A 40 x 10 x 10 mm bar clamped at x = 0, E = 100 kPa, nu = 0.3, 1000 kg/m^3: its first bending
/// period is about 0.1 s. The start: static deflection under 1 g along -Y (2.4 mm at the tip).
struct Cantilever {
  FemMesh fm = box_mesh({40, 10, 10}, {8, 2, 2});
  ElasticModel model;
  Eigen::VectorXd mass, u0, a0, load0;  ///< load0: the deflecting body force (N)
  Cantilever() {
    model = test::model_of(fm, test::material("stable-neo-hookean", 100.0, 0.3, 1000.0));
    test::constrain(model, fm, "xmin", -1);
    mass = lumped_node_masses(model);
    NonlinearSolver solver(model, PETSC_COMM_SELF);
    load0 = gravity_forces(model, {0, -units::kStandardGravity, 0});
    ScaledLoads load{Eigen::VectorXd::Zero(model.num_dofs()), load0};
    const SolveStats st = solver.solve(load, step_controls());
    EXPECT_TRUE(st.valid);
    u0 = solver.assembler().gather(solver.displacement());
    model.external_force.resize(0);  // released: free vibration
    // The released state is not an equilibrium: a0 = -M^-1 grad W(u0) (0 at the clamp).
    const VecHandle g = solver.assembler().create_vector();
    EXPECT_TRUE(solver.assembler().gradient(solver.displacement(), g));
    a0 = -solver.assembler().gather(g);
    for (int n = 0; n < mass.size(); ++n) a0.segment<3>(3 * n) /= mass[n];
  }
  double tip_deflection(const Eigen::VectorXd& u) const {
    double d = 0.0;
    for (int a : fm.sets.at("xmax").nodes) d = std::min(d, u[3 * a + 1]);
    return d;
  }
};

struct Trajectory {
  std::vector<Eigen::VectorXd> u;  ///< per step (u[0]: the start)
  std::vector<double> energy;      ///< kinetic + elastic (mJ) per step
  int newton = 0;
};

/// `steps` steps of `scheme` with time step h from the bar's static deflection at rest, the
/// body force released at once (release_s = 0: free vibration from t = 0) or smoothly over
/// release_s seconds, f(t) = f0 (1 + cos(pi t / release_s)) / 2 (a smooth solution, for the
/// convergence order: an abrupt release excites modes no coarse step resolves).
Trajectory integrate(Cantilever& bar, TimeScheme scheme, double h, int steps, double damping = 0.0,
                     double release_s = 0.0, double stiffness_damping = 0.0) {
  ElasticModel& model = bar.model;
  NonlinearSolver solver(model, PETSC_COMM_SELF);
  Assembler& a = solver.assembler();
  TimeIntegrator ti(scheme, h, damping, stiffness_damping);
  if (stiffness_damping > 0) model.damping_matrix = rest_stiffness_matrices(model);
  ti.start(bar.u0, release_s > 0 ? Eigen::VectorXd() : bar.a0);  // a smooth release starts in equilibrium
  double t_next = 0.0;  // the force of a step: at its end (implicit)
  const LoadFunction released = [&](double, ElasticModel& m) {
    m.prescribed_u.setZero();
    if (release_s > 0 && t_next < release_s) m.external_force = 0.5 * (1 + std::cos(M_PI * t_next / release_s)) * bar.load0;
    else m.external_force.resize(0);
  };
  Trajectory t;
  VecHandle x = a.create_vector();
  auto total_energy = [&](const Eigen::VectorXd& u) {
    model.inertia_weight.resize(0);  // the physical energy: elastic + kinetic (free vibration)
    model.damping_weight = 0.0;
    model.external_force.resize(0);
    a.scatter(u, x);
    double W = 0;
    EXPECT_TRUE(a.energy(x, &W));
    return W + ti.kinetic_energy(bar.mass);
  };
  t.u.push_back(bar.u0);
  t.energy.push_back(total_energy(bar.u0));
  for (int k = 0; k < steps; ++k) {
    t_next = (k + 1) * h;
    ti.set_step_term(bar.mass, model);
    const SolveStats st = solver.solve_from(t.u.back(), released, step_controls());
    EXPECT_TRUE(st.valid) << time_scheme_name(scheme) << " step " << k;
    t.newton += st.newton_iterations;
    const Eigen::VectorXd u = a.gather(solver.displacement());
    ti.advance(u);
    t.u.push_back(u);
    t.energy.push_back(total_energy(u));
  }
  model.inertia_weight.resize(0);
  model.damping_weight = 0.0;
  model.damping_matrix.clear();
  model.external_force.resize(0);
  return t;
}

constexpr double kPeriod = 0.1;  // s, about the bar's first bending period

TEST(TimeIntegration, UndampedFreeVibrationDoesNotGainEnergy) {
  Cantilever bar;
  ASSERT_LT(bar.tip_deflection(bar.u0), -1.0);  // mm: a real deflection to release
  const double h = kPeriod / 20;
  const int steps = 60;  // three periods
  std::vector<double> finals;  // per scheme, the final energy
  for (TimeScheme s : {TimeScheme::kImplicitEuler, TimeScheme::kBdf2, TimeScheme::kNewmark}) {
    const Trajectory t = integrate(bar, s, h, steps);
    const double E0 = t.energy.front();
    double Emax = E0, Emin = E0, max_rise = 0.0, first_period = 0.0, last_period = 0.0;
    for (std::size_t k = 1; k < t.energy.size(); ++k) {
      Emax = std::max(Emax, t.energy[k]);
      Emin = std::min(Emin, t.energy[k]);
      max_rise = std::max(max_rise, t.energy[k] - t.energy[k - 1]);
      if (k <= 20) first_period += t.energy[k] / 20;  // mean over each period's 20 steps
      if (k > 40) last_period += t.energy[k] / 20;
    }
    const double Efinal = t.energy.back();
    std::printf("%-8s h = T/20, 3 periods: E0 %.4g mJ; E / E0 - 1 in [%.3g, %.3g], final %.4g; largest rise in one "
                "step / E0 %.3g; mean E over the 3rd period / over the 1st %.5f; %d Newton its\n",
                time_scheme_name(s), E0, Emin / E0 - 1, Emax / E0 - 1, Efinal / E0 - 1, max_rise / E0,
                last_period / first_period, t.newton);
    finals.push_back(Efinal);
    if (s == TimeScheme::kNewmark) {
      // Trapezoidal: conserving for a linear system; here the energy oscillates by O(h^2)
      // (finite strain) around its start without drifting.
      EXPECT_LT(std::abs(Emax / E0 - 1), 5e-3);
      EXPECT_LT(std::abs(Emin / E0 - 1), 5e-3);
      EXPECT_LT(last_period, first_period * (1 + 1e-3));
    } else {
      EXPECT_LE(max_rise, 1e-9 * E0) << time_scheme_name(s);  // no step gains energy
      EXPECT_LT(Efinal, 0.9 * E0) << time_scheme_name(s);     // numerical dissipation
    }
  }
  EXPECT_LT(finals[0], finals[1]);  // implicit Euler dissipates far more than BDF2 at the same h
}

// A head's lumped masses count only the tissue inside the skin (c_e = 0 for air tets): the bar's
// part beyond x = 30 mm is "outside" (its nodes massless but for the tets they share), the part at
// 20..30 mm half inside. Undamped, still no step of euler or bdf2 gains energy, and Newmark's
// energy stays at its start (the massless nodes follow the elastic equilibrium).
TEST(TimeIntegration, UndampedFreeVibrationWithTissueSharesDoesNotGainEnergy) {
  Cantilever bar;
  const TetMesh& m = bar.model.mesh;
  std::vector<double> share(static_cast<std::size_t>(m.num_tets()));
  for (int e = 0; e < m.num_tets(); ++e) {
    const double x = 0.25 * (m.V(m.T(e, 0), 0) + m.V(m.T(e, 1), 0) + m.V(m.T(e, 2), 0) + m.V(m.T(e, 3), 0));
    share[static_cast<std::size_t>(e)] = x > 30 ? 0.0 : x > 20 ? 0.5 : 1.0;
  }
  const Eigen::VectorXd whole = bar.mass;
  bar.mass = lumped_node_masses(bar.model, share);
  EXPECT_NEAR(bar.mass.sum(), 0.625 * whole.sum(), 1e-9 * whole.sum());  // 20 + 5 of the bar's 40 mm
  int massless = 0;
  for (int n = 0; n < bar.mass.size(); ++n) {  // a0 = -M^-1 grad W(u0) with the new masses, 0 where m_a = 0
    const double scale = bar.mass[n] > 0 ? whole[n] / bar.mass[n] : 0.0;
    bar.a0.segment<3>(3 * n) *= scale;
    massless += bar.mass[n] == 0.0;
  }
  EXPECT_GT(massless, 0);
  for (TimeScheme s : {TimeScheme::kImplicitEuler, TimeScheme::kBdf2, TimeScheme::kNewmark}) {
    const Trajectory t = integrate(bar, s, kPeriod / 20, 40);
    const double E0 = t.energy.front();
    double Emax = E0, max_rise = 0.0;
    for (std::size_t k = 1; k < t.energy.size(); ++k) {
      Emax = std::max(Emax, t.energy[k]);
      max_rise = std::max(max_rise, t.energy[k] - t.energy[k - 1]);
    }
    std::printf("%-8s shares 1 / 0.5 / 0, h = T/20, 2 periods: E / E0 - 1 at most %.3g, final %.4g; largest rise in one step / E0 %.3g\n",
                time_scheme_name(s), Emax / E0 - 1, t.energy.back() / E0 - 1, max_rise / E0);
    if (s == TimeScheme::kNewmark) EXPECT_LT(Emax / E0 - 1, 5e-3);
    else EXPECT_LE(max_rise, 1e-9 * E0) << time_scheme_name(s);
  }
  EXPECT_THROW(lumped_node_masses(bar.model, std::vector<double>(3, 1.0)), std::invalid_argument);
}

TEST(TimeIntegration, MassDampingDissipatesEnergy) {
  Cantilever bar;
  const Trajectory t = integrate(bar, TimeScheme::kNewmark, kPeriod / 20, 40, 20.0);
  for (std::size_t k = 1; k < t.energy.size(); ++k) EXPECT_LE(t.energy[k], t.energy[k - 1] * (1 + 1e-9)) << k;
  // alpha = 20/s: the energy decays like exp(-alpha t) for mass-proportional damping.
  const double ratio = t.energy.back() / t.energy.front();
  std::printf("newmark alpha = 20/s, 2 periods: E / E0 = %.4f (exp(-alpha t) = %.4f)\n", ratio, std::exp(-20.0 * 0.2));
  EXPECT_LT(ratio, 0.1);
  EXPECT_GT(ratio, 0.005);
}

TEST(TimeIntegration, StiffnessDampingDissipatesEnergyInEveryScheme) {
  Cantilever bar;
  // beta = 2 ms: the first mode (omega = 2 pi / T = 63/s) is damped at zeta = beta omega / 2 = 6 %,
  // higher modes more (the energy falls like exp(-beta omega^2 t) per mode).
  const double beta = 0.002;
  for (TimeScheme s : {TimeScheme::kImplicitEuler, TimeScheme::kBdf2, TimeScheme::kNewmark}) {
    const double undamped = integrate(bar, s, kPeriod / 20, 40).energy.back();
    const Trajectory t = integrate(bar, s, kPeriod / 20, 40, 0.0, 0.0, beta);
    if (s != TimeScheme::kBdf2)  // BDF2's energy is not monotone step by step (a two-step method)
      for (std::size_t k = 1; k < t.energy.size(); ++k) EXPECT_LE(t.energy[k], t.energy[k - 1] * (1 + 1e-9)) << k;
    const double ratio = t.energy.back() / t.energy.front();
    std::printf("%-8s beta = %g s, 2 periods: E / E0 = %.4f (undamped %.4f; exp(-beta omega^2 t) = %.4f)\n",
                time_scheme_name(s), beta, ratio, undamped / t.energy.front(),
                std::exp(-beta * std::pow(2 * M_PI / kPeriod, 2) * 0.2));
    EXPECT_LT(t.energy.back(), 0.8 * undamped) << time_scheme_name(s);
  }
}

TEST(TimeIntegration, ErrorFallsWithTheSchemesOrder) {
  Cantilever bar;
  // Half a period with the load released smoothly over it; the reference: Newmark at T/320.
  const double T = 0.5 * kPeriod, release = 0.5 * kPeriod;
  const int fine = 320;
  const Eigen::VectorXd ref = integrate(bar, TimeScheme::kNewmark, T / fine, fine, 0.0, release).u.back();
  const double scale = (ref - bar.u0).cwiseAbs().maxCoeff() + bar.u0.cwiseAbs().maxCoeff();
  for (TimeScheme s : {TimeScheme::kImplicitEuler, TimeScheme::kBdf2, TimeScheme::kNewmark}) {
    std::vector<double> err;
    for (int steps : {20, 40, 80}) err.push_back((integrate(bar, s, T / steps, steps, 0.0, release).u.back() - ref).cwiseAbs().maxCoeff());
    const double order1 = std::log2(err[0] / err[1]), order2 = std::log2(err[1] / err[2]);
    std::printf("%-8s error at t = T (max |u - u_ref|, mm; T = 0.05 s): h = T/20 %.3g, T/40 %.3g, T/80 %.3g (scale %.3g mm); "
                "observed order %.2f, %.2f\n",
                time_scheme_name(s), err[0], err[1], err[2], scale, order1, order2);
    const double expected = s == TimeScheme::kImplicitEuler ? 1.0 : 2.0;
    EXPECT_NEAR(order1, expected, 0.2) << time_scheme_name(s);
    EXPECT_NEAR(order2, expected, 0.2) << time_scheme_name(s);
  }
}

// ---- the [inertia] table ---------------------------------------------------------------------

TEST(InertiaSettings, ParsedAndCheckedOnParse) {
  auto parse = [](const std::string& text, std::vector<std::string> effects) {
    HeadMaterials m;
    parse_effect_tables(toml::parse(text), effects, "scene.toml", m);
    return m;
  };
  const std::vector<std::string> fx = {"elasticity", "inertia"};
  const HeadMaterials m = parse("[inertia]\nscheme = \"newmark\"\ndamping = 5\nsubsteps = 4\n", fx);
  EXPECT_EQ(m.inertia.scheme, "newmark");
  EXPECT_EQ(m.inertia.damping, 5.0);
  EXPECT_EQ(m.inertia.substeps, 4);
  EXPECT_THROW(parse("[inertia]\nscheme = \"rk4\"\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\ndamping = nan\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\ndamping = -1\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\nsubsteps = 0\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\nframe_interval = 0\n", fx), InputError);
  EXPECT_EQ(parse("[inertia]\nstiffness_damping = 0.002\n", fx).inertia.stiffness_damping, 0.002);
  EXPECT_THROW(parse("[inertia]\nstiffness_damping = -0.001\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\nstiffness_damping = nan\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\nstiffness_damping = 11\n", fx), InputError);
  EXPECT_THROW(parse("[inertia]\ntimestep = 0.01\n", fx), InputError);  // unknown key
  EXPECT_THROW(parse("[inertia]\nsubsteps = 2\n", {"elasticity"}), InputError);  // effect not listed
  // A sweep integrates its [[sequences]] in time; inertia without one is an error.
  const std::string spec = "name = \"t\"\neffects = [\"elasticity\", \"inertia\"]\n"
                           "[identities]\ntemplate = true\n[[expressions]]\nkind = \"neutral\"\n";
  try {
    sweep::parse_spec_text(spec, "spec.toml");
    ADD_FAILURE() << "a sweep spec with inertia and no sequence was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("spec.toml: effects: 'inertia' integrates the frames of a sequence"),
              std::string::npos) << e.what();
  }
  EXPECT_THROW(TimeIntegrator(TimeScheme::kBdf2, 0.01, 0.0, -1.0), std::invalid_argument);
  EXPECT_THROW(TimeIntegrator(TimeScheme::kBdf2, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(TimeIntegrator(TimeScheme::kBdf2, 0.01, NAN), std::invalid_argument);
}

}  // namespace
