// softdeca sweep SPEC --out FILE.h5: the MPI-parallel identity x expression x material sweep
// (mpi/driver.hpp). Run under mpirun/srun; --restart continues an interrupted run.
#include <stdexcept>

#include "cli/command.hpp"
#include "mpi/driver.hpp"
#include "sweep/evaluator.hpp"

namespace softdeca::cli {

void register_sweep(Registrar& r) {
  static mpi::SweepOptions options;
  CLI::App* sub = r.add("sweep", "run a sweep spec on all MPI ranks into one HDF5 results file", [] {
#ifdef SOFTDECA_HAVE_FEM
    return mpi::run_sweep(options, sweep::make_fem_evaluator);
#else
    return mpi::run_sweep(options, [](const sweep::SweepSpec&, MPI_Comm) -> std::unique_ptr<sweep::SampleEvaluator> {
      throw std::runtime_error("this softdeca was built without the FEM (no fem::HeadSimulator implementation): "
                               "cannot evaluate samples");
    });
#endif
  });
  mpi::add_sweep_options(*sub, options);
}

}  // namespace softdeca::cli
