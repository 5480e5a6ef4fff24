#include "mpi/driver.hpp"

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "mpi/parallel_h5.hpp"
#include "mpi/signals.hpp"
#include "mpi/work_queue.hpp"
#include "sweep/results.hpp"

namespace fs = std::filesystem;

namespace softdeca::mpi {

void add_sweep_options(CLI::App& app, SweepOptions& o) {
  app.add_option("spec", o.spec, "sweep spec (TOML, e.g. inputs/sweeps/demo.toml)")->required();
  app.add_option("--out", o.out, "results file (HDF5), e.g. outputs/sweep/results.h5")->required();
  app.add_option("--ranks-per-sample", o.ranks_per_sample, "ranks solving one sample together (divides the rank count)");
  app.add_flag("--restart", o.restart, "continue FILE: run only rows not done (same spec required)");
  app.add_flag("--retry-failed", o.retry_failed, "with --restart: run the failed rows again too");
  app.add_option("--checkpoint-every", o.checkpoint_every, "samples between flushes of the results file");
  app.add_option("--slice", o.slice, "i/n: run only the i-th of n row blocks (job arrays; join with softdeca merge)");
  app.add_option("--progress-seconds", o.progress_seconds, "seconds between progress lines on rank 0");
}

std::pair<long long, long long> slice_rows(const std::string& slice, long long n) {
  long long i = -1, k = -1;
  char slash = 0, extra = 0;
  std::istringstream ss(slice);
  if (!(ss >> i >> slash >> k) || slash != '/' || (ss >> extra) || k < 1 || i < 0 || i >= k)
    throw InputError("", "--slice", "expected i/n with 0 <= i < n (got '" + slice + "')");
  return {n * i / k, n * (i + 1) / k};
}

std::string summary_path(const std::string& out) {
  fs::path p(out);
  return (p.parent_path() / (p.stem().string() + ".summary.json")).string();
}

namespace {

/// Per-rank timings and counts, gathered on rank 0 for summary.json.
struct RankFigures {
  double samples = 0, failed = 0, abandoned = 0, identities = 0;
  double compute_seconds = 0, prepare_seconds = 0, hdf5_seconds = 0, wait_seconds = 0;
  double peak_rss_mb = 0, row_write_seconds = 0, open_close_seconds = 0;
  static constexpr int kCount = 11;
  void to(double* v) const {
    double a[kCount] = {samples, failed, abandoned, identities, compute_seconds, prepare_seconds,
                        hdf5_seconds, wait_seconds, peak_rss_mb, row_write_seconds, open_close_seconds};
    std::copy(a, a + kCount, v);
  }
};

double peak_rss_mb() {
  struct rusage ru = {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux: kilobytes
}

/// Rank 0 checks something and every rank learns the outcome: the same InputError everywhere
/// (message printed once, by rank 0).
template <class F>
void rank0_check(MPI_Comm world, F&& check) {
  int rank = 0;
  MPI_Comm_rank(world, &rank);
  int code = 0;  // 0 ok, 2 input error, 1 other error
  std::string message;
  if (rank == 0) {
    try {
      check();
    } catch (const InputError& e) {
      code = 2;
      message = e.what();
    } catch (const std::exception& e) {
      code = 1;
      message = e.what();
    }
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, world);
  if (code == 0) return;
  if (rank != 0) message.clear();  // printed by rank 0 only
  if (code == 2) throw InputError("", "", message.empty() ? "(see rank 0)" : message);
  throw std::runtime_error(message.empty() ? "(see rank 0)" : message);
}

bool all_finite(const RowMatX3d& m) { return m.size() > 0 && m.allFinite(); }

std::string format_eta(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

int run_sweep(const SweepOptions& o, const sweep::EvaluatorFactory& make_evaluator, MPI_Comm world) {
  Timer wall;
  int rank = 0, size = 1;
  MPI_Comm_rank(world, &rank);
  MPI_Comm_size(world, &size);
  install_stop_signals();

  // ---- input: every rank parses the same spec to the same samples ----
  const sweep::SweepSpec spec = sweep::parse_spec(o.spec);
  const std::vector<sweep::Sample> samples = sweep::expand_samples(spec);
  const long long N = static_cast<long long>(samples.size());
  if (o.ranks_per_sample < 1 || size % o.ranks_per_sample != 0)
    throw InputError("", "--ranks-per-sample", "must divide the rank count " + std::to_string(size) +
                                                   " (got " + std::to_string(o.ranks_per_sample) + ")");
  if (o.checkpoint_every < 1) throw InputError("", "--checkpoint-every", "expected >= 1");
  const auto [first_row, last_row] = slice_rows(o.slice, N);
  if (o.out.empty()) throw InputError("", "--out", "missing (expected FILE.h5)");
  if (o.retry_failed && !o.restart) throw InputError("", "--retry-failed", "only with --restart (it re-runs failed rows of an existing file)");

  // ---- the output file: checked on rank 0 before anything expensive happens ----
  bool exists = false;
  sweep::ResultsInfo existing;
  rank0_check(world, [&] {
    const fs::path out(o.out);
    if (fs::is_directory(out)) throw InputError(o.out, "--out", "is a directory (expected a results file path, e.g. DIR/results.h5)");
    exists = fs::exists(out);
    if (exists && !o.restart)
      throw InputError(o.out, "--out", "exists; pass --restart to continue it (or choose another path)");
    if (exists) {
      existing = sweep::inspect_results(o.out);
      if (existing.spec_hash != spec.hash)
        throw InputError(o.out, "/meta/spec_hash", "is " + existing.spec_hash + " but " + o.spec + " hashes to " +
                                                       spec.hash + ": the file belongs to another sweep spec; refusing to restart (file left untouched)");
      if (existing.num_samples != N)
        throw InputError(o.out, "/meta/num_samples", "differs from the spec's sample count");
    } else if (out.has_parent_path()) {
      fs::create_directories(out.parent_path());
    }
  });
  int exists_flag = exists;
  MPI_Bcast(&exists_flag, 1, MPI_INT, 0, world);
  exists = exists_flag;

  // ---- rank groups and their evaluators ----
  const int k = o.ranks_per_sample;
  const int group = rank / k;
  MPI_Comm group_comm = MPI_COMM_NULL;
  MPI_Comm_split(world, group, rank, &group_comm);
  int group_rank = 0;
  MPI_Comm_rank(group_comm, &group_rank);
  const bool leader = group_rank == 0;
  log::info("sweep %s (hash %s): %lld samples (%zu identities x %zu expressions x %lld materials), rows %lld..%lld, "
            "%d ranks in %d groups of %d", spec.name.c_str(), spec.hash.c_str(), N, spec.identities.size(),
            spec.expressions.size(), N / std::max<long long>(1, (long long)(spec.identities.size() * spec.expressions.size())),
            first_row, last_row, size, size / k, k);

  RankFigures fig;
  Timer t;
  std::unique_ptr<sweep::SampleEvaluator> evaluator = make_evaluator(spec, group_comm);
  const sweep::ResultsLayout layout = evaluator->layout();
  fig.prepare_seconds += t.seconds();

  // ---- create or verify the file; the list of rows still to do ----
  std::vector<long long> todo;
  t.reset();
  rank0_check(world, [&] {
    if (!exists) {
      sweep::create_results(o.out, spec, samples, layout);
      const fs::path out(o.out);
      fs::path xmf = out;
      xmf.replace_extension(".xmf");
      sweep::write_xdmf(xmf.string(), out.filename().string(), N, layout.num_vertices, layout.faces.rows());
      existing = sweep::inspect_results(o.out);
    } else if (existing.num_vertices != layout.num_vertices) {
      throw InputError(o.out, "/meta/num_vertices", "differs from this build's skin (" +
                                                        std::to_string(layout.num_vertices) + ")");
    }
    for (long long r = first_row; r < last_row; ++r)
      if (existing.status[r] == sweep::kPending || (o.retry_failed && existing.status[r] == sweep::kFailed))
        todo.push_back(r);
  });
  long long T = static_cast<long long>(todo.size());
  MPI_Bcast(&T, 1, MPI_LONG_LONG, 0, world);
  todo.resize(T);
  if (T) MPI_Bcast(todo.data(), static_cast<int>(T), MPI_LONG_LONG, 0, world);
  if (exists) log::info("restart: %lld of %lld rows in this slice still to do", T, last_row - first_row);

  Timer ot;
  h5::Handle file = open_parallel(o.out, world, false);
  std::unique_ptr<sweep::RowWriter> writer = std::make_unique<sweep::RowWriter>(file);
  fig.open_close_seconds += ot.seconds();
  fig.hdf5_seconds += t.seconds();

  // ---- the work loop ----
  WorkQueue queue(world, T);
  const long long C = o.checkpoint_every;
  long long next_checkpoint = C;  // checkpoints at positions C, 2C, ... < T
  int checkpoints = 0;
  int prepared_identity = -1;
  bool identity_ok = false;
  std::string identity_error;
  Timer progress_timer;
  long long run_done = 0, run_failed = 0;
  const Timer loop_timer;

  while (true) {
    long long p = 0;
    if (leader) {
      if (stop_signal()) queue.stop();
      p = queue.next();
    }
    MPI_Bcast(&p, 1, MPI_LONG_LONG, 0, group_comm);
    while (next_checkpoint < T && next_checkpoint <= p) {
      // Waiting for the other groups to finish their current sample is load imbalance, not I/O:
      // time it separately from the flush itself.
      Timer w;
      MPI_Barrier(world);
      fig.wait_seconds += w.seconds();
      Timer f;
      h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "checkpoint flush");
      fig.hdf5_seconds += f.seconds();
      next_checkpoint += C;
      ++checkpoints;
    }
    if (p >= T) break;
    const sweep::Sample& sample = samples[todo[p]];

    if (sample.identity != prepared_identity) {
      Timer pt;
      int ok = 1;
      identity_error.clear();
      try {
        evaluator->prepare_identity(spec.identities[sample.identity]);
      } catch (const std::exception& e) {
        ok = 0;
        identity_error = std::string("identity ") + spec.identities[sample.identity].name + ": " + e.what();
      }
      MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, group_comm);
      if (!ok && identity_error.empty()) identity_error = "identity preparation failed on another rank of the group";
      if (!ok && leader) log::all("%s", identity_error.c_str());
      identity_ok = ok;
      prepared_identity = sample.identity;
      fig.prepare_seconds += pt.seconds();
      fig.identities += 1;
    }

    // Solve, retrying with halved load steps; the leader decides (results live on it).
    Timer st;
    fem::SolveControls ctl;
    ctl.initial_step = spec.solver.initial_step;
    ctl.min_step = spec.solver.min_step;
    ctl.rtol = spec.solver.rtol;
    ctl.atol = spec.solver.atol;
    ctl.max_newton = spec.solver.max_newton;
    fem::SampleResult result;
    std::string reason;
    int tries = 0, outcome = 0;  // outcome: 1 done, 2 failed, 3 abandoned (stop signal)
    if (!identity_ok) {
      outcome = 2;
      reason = identity_error;
    }
    while (outcome == 0) {
      ++tries;
      int ok = 1;
      try {
        result = evaluator->evaluate(sample, ctl);
      } catch (const std::exception& e) {
        ok = 0;
        reason = e.what();
      }
      int verdict = 0;
      if (leader) {
        if (ok && result.stats.converged && all_finite(result.skin)) verdict = 1;
        else if (ok && result.stats.converged) reason = "non-finite positions";
        else if (ok) reason = "not converged (" + (result.stats.snes_reason.empty() ? std::string("no reason") : result.stats.snes_reason) + ")";
        if (verdict == 0) {
          const bool more = tries <= spec.solver.retries && ctl.initial_step / 2 >= ctl.min_step;
          if (!more) verdict = 2;
          else if (stop_signal()) verdict = 3;
        }
      }
      MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, group_comm);
      MPI_Bcast(&verdict, 1, MPI_INT, 0, group_comm);
      if (verdict != 0) outcome = verdict;
      else ctl.initial_step /= 2;
    }
    const double solve_seconds = st.seconds();
    fig.compute_seconds += solve_seconds;

    if (leader) {
      if (outcome == 3) {
        fig.abandoned += 1;  // stays pending: a restart runs it
      } else {
        sweep::RowInfo info;
        info.tries = tries;
        info.initial_step = ctl.initial_step;
        info.group = group;
        info.rank = rank;
        info.wall_seconds = solve_seconds;
        const bool done = outcome == 1;
        if (done && reason.empty()) reason = result.stats.snes_reason;
        if (!done && tries > 1) reason = "after " + std::to_string(tries) + " tries: " + reason;
        Timer wt;
        writer->write(sample.row, result.skin, result.linear, sweep::stats_row(result.stats, info), reason,
                      done ? sweep::kDone : sweep::kFailed);
        fig.hdf5_seconds += wt.seconds();
        fig.row_write_seconds += wt.seconds();
        queue.count_finished(!done);
        fig.samples += 1;
        fig.failed += !done;
        run_done += done;
        run_failed += !done;
      }
    }
    if (rank == 0 && progress_timer.seconds() >= o.progress_seconds) {
      progress_timer.reset();
      const auto pr = queue.progress();
      const double elapsed = loop_timer.seconds();
      const double rate = pr.finished / std::max(elapsed, 1e-9);
      log::info("progress: %lld/%lld done (%lld failed), %.3g samples/s, ETA %s", (long long)pr.finished, T,
                (long long)pr.failed, rate, format_eta((T - pr.finished) / rate).c_str());
    }
  }

  // ---- final flush and close (collective), then the summary on rank 0 ----
  Timer fw;
  MPI_Barrier(world);
  fig.wait_seconds += fw.seconds();
  Timer ft;
  h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "final flush");
  Timer ct;
  writer.reset();
  file.reset();
  fig.open_close_seconds += ct.seconds();
  fig.hdf5_seconds += ft.seconds();
  const double loop_seconds = loop_timer.seconds();
  int signaled = stop_signal();
  MPI_Allreduce(MPI_IN_PLACE, &signaled, 1, MPI_INT, MPI_MAX, world);
  MPI_Comm_free(&group_comm);
  // (WorkQueue's window is freed when `queue` leaves scope below; keep it alive until here.)

  fig.peak_rss_mb = peak_rss_mb();
  std::vector<double> mine(RankFigures::kCount), all(RankFigures::kCount * size);
  fig.to(mine.data());
  MPI_Gather(mine.data(), RankFigures::kCount, MPI_DOUBLE, all.data(), RankFigures::kCount, MPI_DOUBLE, 0, world);

  int code = kExitOk;
  if (rank == 0) {
    const sweep::ResultsInfo after = sweep::inspect_results(o.out);
    long long pending = 0, done = 0, failed = 0;
    for (long long r = first_row; r < last_row; ++r) {
      pending += after.status[r] == sweep::kPending;
      done += after.status[r] == sweep::kDone;
      failed += after.status[r] == sweep::kFailed;
    }
    if (pending > 0) code = signaled ? kExitRequeue : kExitFailure;
    const double wall_seconds = wall.seconds();
    Json j;
    j["command"] = "sweep";
    j["spec"] = o.spec;
    j["spec_name"] = spec.name;
    j["spec_hash"] = spec.hash;
    j["out"] = o.out;
    j["evaluator"] = layout.evaluator;
    j["ranks"] = size;
    j["ranks_per_sample"] = k;
    j["groups"] = size / k;
    j["slice"] = o.slice;
    j["rows"] = {first_row, last_row};
    j["restart"] = exists;
    j["samples_total"] = N;
    j["samples_in_slice"] = last_row - first_row;
    j["todo_at_start"] = T;
    j["finished_this_run"] = run_done + run_failed;
    double h5 = 0, compute = 0, prepare = 0, wait = 0, rss = 0, finished = 0, failed_run = 0;
    Json per_rank = Json::array();
    for (int r = 0; r < size; ++r) {
      const double* v = &all[r * RankFigures::kCount];
      finished += v[0];
      failed_run += v[1];
      compute += v[4];
      prepare += v[5];
      h5 += v[6];
      wait += v[7];
      rss = std::max(rss, v[8]);
      per_rank.push_back({{"rank", r}, {"group", r / k}, {"samples_written", v[0]}, {"failed", v[1]},
                          {"abandoned", v[2]}, {"identities_prepared", v[3]}, {"compute_seconds", v[4]},
                          {"prepare_seconds", v[5]}, {"hdf5_seconds", v[6]}, {"checkpoint_wait_seconds", v[7]},
                          {"hdf5_row_write_seconds", v[9]}, {"hdf5_open_close_seconds", v[10]},
                          {"peak_rss_mb", v[8]}});
    }
    j["done_this_run"] = finished - failed_run;
    j["failed_this_run"] = failed_run;
    j["status"] = {{"done", done}, {"failed", failed}, {"pending", pending}};
    j["checkpoints"] = checkpoints;
    j["wall_seconds"] = wall_seconds;
    j["loop_seconds"] = loop_seconds;
    j["samples_per_second"] = finished / std::max(loop_seconds, 1e-9);
    j["hdf5_seconds"] = h5;
    j["hdf5_fraction"] = h5 / std::max(wall_seconds * size, 1e-9);
    j["checkpoint_wait_seconds"] = wait;
    j["compute_seconds"] = compute;
    j["prepare_seconds"] = prepare;
    j["peak_rss_mb_max"] = rss;
    j["per_rank"] = per_rank;
    // Failed rows with their reasons (first 200).
    Json failures = Json::array();
    if (failed > 0) {
      h5::Handle f = h5::open_file(o.out, false);
      h5::Handle ds(H5Dopen2(f, "samples/reason", H5P_DEFAULT));
      h5::Handle type(H5Dget_type(ds));
      std::vector<char> text(static_cast<std::size_t>(N) * sweep::kReasonLength);
      if (N) H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
      for (long long r = first_row; r < last_row && failures.size() < 200; ++r)
        if (after.status[r] == sweep::kFailed)
          failures.push_back({{"row", r}, {"reason", std::string(text.data() + r * sweep::kReasonLength,
                                                                 strnlen(text.data() + r * sweep::kReasonLength, sweep::kReasonLength))}});
    }
    j["failures"] = failures;
    j["stopped_by_signal"] = signaled;
    j["exit_code"] = code;
    write_json_atomic(summary_path(o.out), j);
    if (first_row == 0 && last_row == N)  // a whole run: also the folder's summary.json
      write_json_atomic((fs::path(o.out).parent_path() / "summary.json").string(), j);
    log::info("sweep %s: %lld done, %lld failed, %lld pending in rows %lld..%lld; %.3g samples/s, HDF5 %.2f%% of "
              "wall time; summary %s", code == kExitOk ? "complete" : (code == kExitRequeue ? "interrupted (exit 75: requeue)" : "incomplete"),
              done, failed, pending, first_row, last_row, finished / std::max(loop_seconds, 1e-9),
              100.0 * h5 / std::max(wall_seconds * size, 1e-9), summary_path(o.out).c_str());
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, world);
  return code;
}

}  // namespace softdeca::mpi
