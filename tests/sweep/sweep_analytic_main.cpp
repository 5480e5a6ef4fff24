// TEST ONLY: `softdeca sweep` with the analytic evaluator instead of the FEM, for the fault,
// signal, Slurm and benchmark tests of the driver. Same options as `softdeca sweep`, plus the
// analytic cost/failure knobs and --pid-dir (each rank writes DIR/rank<r>.pid for kill tests).
#include <mpi.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fstream>

#include "analytic_evaluator.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "mpi/driver.hpp"

using namespace softdeca;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  log::set_rank(rank);
  CLI::App app{"softdeca_sweep_analytic: the sweep driver with a closed-form test evaluator"};
  mpi::SweepOptions options;
  sweep::testing::AnalyticOptions analytic;
  std::string pid_dir;
  mpi::add_sweep_options(app, options);
  app.add_option("--cost-ms", analytic.cost_ms, "busy compute per sample");
  app.add_option("--sleep-ms", analytic.sleep_ms, "sleep per sample");
  app.add_option("--physics-version", analytic.physics_version, "physics version the stand-in records");
  app.add_option("--physics-options", analytic.physics_options, "result-changing options the stand-in records");
  app.add_option("--retry-every", analytic.retry_every, "rows r % M == 1 need small load steps");
  app.add_option("--fail-every", analytic.fail_every, "rows r % M == 2 never converge");
  app.add_option("--pid-dir", pid_dir, "write DIR/rank<r>.pid");
  int code = kExitOk;
  try {
    app.parse(argc, argv);
    if (!pid_dir.empty()) std::ofstream(pid_dir + "/rank" + std::to_string(rank) + ".pid") << ::getpid() << "\n";
    code = mpi::run_sweep(options, [&](const sweep::SweepSpec& spec, MPI_Comm group) {
      return sweep::testing::make_analytic_evaluator(spec, group, analytic);
    });
  } catch (const CLI::ParseError& e) {
    code = app.exit(e) == 0 ? 0 : kExitBadInput;
  } catch (const InputError& e) {
    log::error("%s", e.what());
    code = kExitBadInput;
  } catch (const std::exception& e) {
    log::error("%s", e.what());
    code = kExitFailure;
  }
  MPI_Finalize();
  return code;
}
