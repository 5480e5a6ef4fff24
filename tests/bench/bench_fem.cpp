// FEM benchmarks: element Hessian throughput (kernel only, and assembled into the PETSc matrix),
// and one quasi-static solve with each linear solver on the same ~30k-DOF mesh.
//   bench_fem --benchmark_out=fem.json     (PETSc options via PETSC_OPTIONS)
#include <benchmark/benchmark.h>
#include <mpi.h>
#include <petscsys.h>

#include "fem/fem_mesh.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/units.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

MaterialPtr flesh() {
  MaterialParams p;
  p.youngs_kpa = 5.0;
  p.poisson = 0.45;
  return make_material(p);
}

// Bar 4:1:1 with cells (4n, n, n), clamped at x = 0, under 2 g gravity along -y (moderate sag).
ElasticModel bar_model(int n, ScaledLoads* loads) {
  const FemMesh fm = box_mesh({40, 10, 10}, {4 * n, n, n}, 0.2, 1);
  ElasticModel m;
  m.mesh = fm.mesh;
  m.materials = {flesh()};
  m.tet_material.assign(fm.mesh.num_tets(), 0);
  DirichletSet s{"xmin", {}};
  for (int v : fm.sets.at("xmin").nodes)
    for (int k = 0; k < 3; ++k) s.dofs.push_back(3 * v + k);
  m.dirichlet = {s};
  m.prescribed_u = Eigen::VectorXd::Zero(m.num_dofs());
  *loads = ScaledLoads{Eigen::VectorXd::Zero(m.num_dofs()), gravity_forces(m, {0, -2 * units::kStandardGravity, 0})};
  return m;
}

void BM_ElementHessianKernel(benchmark::State& state) {
  ScaledLoads loads;
  const ElasticModel m = bar_model(8, &loads);
  std::vector<TetShape> shapes;
  std::vector<Mat34> x;
  for (int t = 0; t < m.mesh.num_tets(); ++t) {
    Mat34 X;
    for (int a = 0; a < 4; ++a) X.col(a) = m.mesh.V.row(m.mesh.T(t, a)).transpose();
    shapes.push_back(p1_shape(X));
    Mat3 F;
    F << 1.1, 0.05, 0, 0.02, 0.95, 0.01, 0, 0.03, 1.02;
    x.push_back(F * X);
  }
  ElementEval ev;
  const bool project = state.range(0) != 0;
  for (auto _ : state) {
    for (size_t t = 0; t < shapes.size(); ++t) {
      p1_element_eval(*m.materials[0], shapes[t], x[t], kTangent, project, ev);
      benchmark::DoNotOptimize(ev.hessian.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(shapes.size()));
  state.counters["tets"] = static_cast<double>(shapes.size());
}
BENCHMARK(BM_ElementHessianKernel)->Arg(0)->Arg(1)->ArgName("project_psd")->Unit(benchmark::kMillisecond);

void BM_AssembleHessian(benchmark::State& state) {
  ScaledLoads loads;
  ElasticModel m = bar_model(static_cast<int>(state.range(0)), &loads);
  Assembler a(m, PETSC_COMM_SELF);
  const VecHandle u = a.create_vector();
  VecSet(u, 0.01);
  for (auto _ : state) a.hessian(u, a.matrix());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(m.mesh.num_tets()));
  state.counters["tets"] = m.mesh.num_tets();
  state.counters["dofs"] = m.num_dofs();
}
BENCHMARK(BM_AssembleHessian)->Arg(8)->Arg(12)->ArgName("n")->Unit(benchmark::kMillisecond);

const char* kSolvers[] = {
    "-ksp_type cg -pc_type gamg",  // project default (+ esteig settings)
    "-ksp_type preonly -pc_type lu -pc_factor_mat_solver_type mumps",
    "-ksp_type preonly -pc_type cholesky -pc_factor_mat_solver_type mumps",
    "-ksp_type preonly -pc_type cholesky -pc_factor_mat_solver_type cholmod",
    "-ksp_type cg -pc_type hypre -pc_hypre_type boomeramg -pc_hypre_boomeramg_strong_threshold 0.5",
};

void BM_Solve(benchmark::State& state) {
  const char* opts = kSolvers[state.range(1)];
  state.SetLabel(opts);
  PetscOptions db = nullptr;
  PetscOptionsCreate(&db);
  PetscOptionsPush(db);
  PetscOptionsInsertString(nullptr, opts);
  SolveStats st;
  for (auto _ : state) {
    ScaledLoads loads;
    ElasticModel m = bar_model(static_cast<int>(state.range(0)), &loads);
    NonlinearSolver solver(m, PETSC_COMM_SELF);
    SolveControls c;
    c.initial_step = 0.5;
    st = solver.solve(loads, c);
    state.counters["dofs"] = m.num_dofs();
  }
  PetscOptionsPop();
  PetscOptionsDestroy(&db);
  state.counters["converged"] = st.converged;
  state.counters["newton"] = st.newton_iterations;
  state.counters["cutbacks"] = st.cutbacks;
  state.counters["linear_s"] = st.linear_solve_seconds;
  state.counters["assembly_s"] = st.assembly_seconds;
}
BENCHMARK(BM_Solve)->ArgsProduct({{8}, {0, 1, 2, 3, 4}})->ArgNames({"n", "solver"})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  {
    PetscSession petsc;
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  }
  MPI_Finalize();
  return 0;
}
