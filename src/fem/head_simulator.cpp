// HeadSimulator (sample_api.hpp): the sweep's view of the head FEM, a thin wrapper of HeadSolver.
#include "fem/head_solver.hpp"
#include "fem/sample_api.hpp"

#include <algorithm>
#include <optional>

#include "fem/sequence.hpp"

namespace softdeca::fem {


struct HeadSimulator::Impl {
  HeadSolver solver;
  bool inertia;
  std::optional<RowMatX3d> previous;  // the sequence's last valid frame's nodes
  Impl(const lhm::HeadModel& m, const std::vector<std::string>& fx, MPI_Comm comm)
      : solver(m, fx, comm), inertia(std::find(fx.begin(), fx.end(), "inertia") != fx.end()) {}
};

HeadSimulator::HeadSimulator(const lhm::HeadModel& model, const std::vector<std::string>& effects, MPI_Comm comm)
    : impl_(new Impl(model, effects, comm)) {}
HeadSimulator::~HeadSimulator() { delete impl_; }

SampleResult HeadSimulator::solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                                  const SolveControls& controls) {
  return impl_->solver.solve(materials, weights, controls);
}

void HeadSimulator::restart_sequence() {
  impl_->solver.restart_sequence();
  impl_->previous.reset();
}

SampleResult HeadSimulator::solve_frame(const HeadMaterials& materials, const std::array<double, 52>& weights,
                                        const std::array<double, 52>* previous_weights, const SolveControls& controls) {
  SolveControls c = controls;
  c.start = SolveStart::kPrevious;  // frames follow each other (as a scene's [sequence])
  const int substeps = impl_->inertia && previous_weights ? materials.inertia.substeps : 1;
  const RowMatX3d* previous = impl_->previous ? &*impl_->previous : nullptr;
  SampleResult r = solve_sequence_frame(impl_->solver, materials, weights, previous_weights, substeps, c, previous);
  if (r.stats.valid) impl_->previous = impl_->solver.node_positions();
  else impl_->previous.reset();  // an invalid state is no start for the next frame
  return r;
}

}  // namespace softdeca::fem
