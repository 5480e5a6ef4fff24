#pragma once
// The MPI sweep driver: `softdeca sweep SPEC --out FILE.h5` (DESIGN §5).
//
// COMM_WORLD is split into rank groups of --ranks-per-sample ranks; each group owns one
// SampleEvaluator (its FEM lives on the group's communicator) and takes the next sample from a
// shared atomic counter whenever it is free. The group's rank 0 writes the sample's row into the
// one results file, opened by every rank through MPI-IO. Checkpoints (collective H5Fflush) fall
// at agreed positions of the counter: a rank that draws position p first joins every checkpoint
// <= p, so all ranks flush the same number of times and each checkpoint covers every row handed
// out before it. SIGTERM/SIGUSR1 stop the counter: groups finish their current sample (or
// abandon it between retries), flush, and the program exits 75.
//
// Identities: an evaluator whose identities are costly (the FEM: fit + activation) gets each
// identity built once over all groups, into the identity cache folder, by the first group that
// needs it (mpi/identity_board.hpp); the others load it, and a group that would wait for an
// identity being built elsewhere builds the next one the run needs meanwhile. Exit codes: 0 every row of the slice done,
// 3 finished with failed rows (0 with --allow-failures), 75 interrupted (requeue), 1 rows left
// pending otherwise, 2 bad input (nothing written).
#include <mpi.h>

#include <string>

#include "sweep/evaluator.hpp"

namespace CLI { class App; }

namespace softdeca::mpi {

struct SweepOptions {
  std::string spec;
  std::string out;
  int ranks_per_sample = 1;
  bool restart = false;
  bool retry_failed = false;     ///< with restart: failed rows run again (they stay failed otherwise)
  int checkpoint_every = 32;     ///< samples between collective flushes
  std::string slice = "0/1";     ///< "i/n": run only the i-th of n contiguous row blocks
  double progress_seconds = 10;  ///< rank 0 reports at most this often
  bool allow_failures = false;   ///< exit 0 (not 3) when the run finished with failed rows
  /// Identity cache folder; "" = the default, `identity-cache` beside the results file; "none"
  /// disables it (every group then prepares each identity it meets itself).
  std::string cache_dir;
  bool reverse_order = false;    ///< hand rows out last first (determinism checks)
};

/// Register the sweep's options on `app` (shared by `softdeca sweep` and test drivers).
void add_sweep_options(CLI::App& app, SweepOptions& options);

/// Rows [first, last) of slice "i/n" of `num_samples` rows. InputError on a malformed slice.
std::pair<long long, long long> slice_rows(const std::string& slice, long long num_samples);

/// Where the summary of results file `out` goes: FILE.h5 -> FILE.summary.json (job-array slices
/// share a folder). A whole run (slice 0/1) also writes it to summary.json in that folder.
std::string summary_path(const std::string& out);

/// The identity cache folder of a run: options.cache_dir, or DIR/identity-cache for --out
/// DIR/FILE.h5; empty when disabled ("none").
std::string identity_cache_dir(const SweepOptions& options);

/// Run the sweep; collective over `world`. Returns the exit code (see above). Throws InputError
/// (on every rank) for bad input before writing anything.
int run_sweep(const SweepOptions& options, const sweep::EvaluatorFactory& make_evaluator,
              MPI_Comm world = MPI_COMM_WORLD);

}  // namespace softdeca::mpi
