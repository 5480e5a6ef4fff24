// softdeca sweep SPEC --out FILE.h5: the MPI-parallel identity x expression x material sweep
// (mpi/driver.hpp) with the production evaluator (LHM fit + head FEM). Run under mpirun/srun;
// --restart continues an interrupted run.
#include "cli/command.hpp"
#include "mpi/driver.hpp"
#include "sweep/evaluator.hpp"

namespace softdeca::cli {

void register_sweep(Registrar& r) {
  static mpi::SweepOptions options;
  CLI::App* sub = r.add("sweep", "run a sweep spec on all MPI ranks into one HDF5 results file",
                        [] { return mpi::run_sweep(options, sweep::make_fem_evaluator); });
  mpi::add_sweep_options(*sub, options);
}

}  // namespace softdeca::cli
