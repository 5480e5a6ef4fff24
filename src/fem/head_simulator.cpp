// HeadSimulator (sample_api.hpp): the sweep's view of the head FEM, a thin wrapper of HeadSolver.
#include "fem/head_solver.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {


struct HeadSimulator::Impl {
  HeadSolver solver;
  Impl(const lhm::HeadModel& m, const std::vector<std::string>& fx, MPI_Comm comm) : solver(m, fx, comm) {}
};

HeadSimulator::HeadSimulator(const lhm::HeadModel& model, const std::vector<std::string>& effects, MPI_Comm comm)
    : impl_(new Impl(model, effects, comm)) {}
HeadSimulator::~HeadSimulator() { delete impl_; }

SampleResult HeadSimulator::solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                                  const SolveControls& controls) {
  return impl_->solver.solve(materials, weights, controls);
}

}  // namespace softdeca::fem
