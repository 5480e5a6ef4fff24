// The sweep driver (mpi/driver.hpp). run_sweep reads top to bottom as its phases:
//   plan_sweep          parse the spec, validate the options (every rank, no communication)
//   check_output        rank 0: may --out be created / restarted?
//   GroupLayout         COMM_WORLD split into rank groups, one evaluator each
//   rows_to_run         rank 0 creates or verifies the results file; every rank gets the todo list
//   run_samples         hand out rows, solve with retries, write rows, checkpoints, progress;
//                       IdentityPreparer builds each identity once over all groups, on demand
//   write_summary       gathered per-rank figures -> summary.json; the exit code
#include "mpi/driver.hpp"

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "mpi/identity_board.hpp"
#include "mpi/parallel_h5.hpp"
#include "core/rank0.hpp"
#include "mpi/signals.hpp"
#include "mpi/work_queue.hpp"
#include "fem/effects/settings.hpp"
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
  app.add_flag("--allow-failures", o.allow_failures, "exit 0 (not 3) when the run finished with failed rows");
  app.add_option("--cache-dir", o.cache_dir,
                 "identity cache folder (default: identity-cache beside the results file; 'none': off)");
  app.add_flag("--reverse-order", o.reverse_order, "hand rows out last first (results are the same: a determinism check)");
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

std::string identity_cache_dir(const SweepOptions& o) {
  if (o.cache_dir == "none") return "";
  if (!o.cache_dir.empty()) return o.cache_dir;
  return (fs::path(o.out).parent_path() / "identity-cache").string();
}

namespace {

// ---- small helpers ---------------------------------------------------------------------------

double peak_rss_mb() {
  struct rusage ru = {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux: kilobytes
}

/// A string from rank `root` of `comm` to all.
void broadcast_string(std::string& s, int root, MPI_Comm comm) {
  long long n = static_cast<long long>(s.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, root, comm);
  s.resize(static_cast<std::size_t>(n));
  if (n) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, root, comm);
}

std::string format_eta(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

// ---- plan: the validated inputs of a run ---------------------------------------------------

struct SweepPlan {
  sweep::SweepSpec spec;
  std::vector<sweep::Sample> samples;
  std::vector<sweep::WorkUnit> units;     ///< expressions (one row) and sequences (their frames)
  long long first_row = 0, last_row = 0;  ///< this run's slice (whole units)
  std::string cache_dir;                  ///< identity cache ("" = off)
  long long num_samples() const { return static_cast<long long>(samples.size()); }
};

/// Parses the spec and checks the options; the same on every rank, no communication.
SweepPlan plan_sweep(const SweepOptions& o, int world_size) {
  SweepPlan plan;
  plan.spec = sweep::parse_spec(o.spec);
  plan.samples = sweep::expand_samples(plan.spec);
  if (o.ranks_per_sample < 1 || world_size % o.ranks_per_sample != 0)
    throw InputError("", "--ranks-per-sample", "must divide the rank count " + std::to_string(world_size) +
                                                   " (got " + std::to_string(o.ranks_per_sample) + ")");
  if (o.checkpoint_every < 1) throw InputError("", "--checkpoint-every", "expected >= 1");
  if (!(o.progress_seconds >= 0)) throw InputError("", "--progress-seconds", "expected >= 0");
  // Slices of whole units: a sequence is never split between slices.
  plan.units = sweep::work_units(plan.samples);
  const long long U = static_cast<long long>(plan.units.size());
  const auto [first_unit, last_unit] = slice_rows(o.slice, U);
  plan.first_row = first_unit < U ? plan.units[first_unit].first_row : plan.num_samples();
  plan.last_row = last_unit < U ? plan.units[last_unit].first_row : plan.num_samples();
  if (o.out.empty()) throw InputError("", "--out", "missing (expected FILE.h5)");
  if (o.retry_failed && !o.restart)
    throw InputError("", "--retry-failed", "only with --restart (it re-runs failed rows of an existing file)");
  plan.cache_dir = identity_cache_dir(o);
  return plan;
}

/// Rank 0: may `--out` be written? Returns (on every rank) whether it exists (a restart).
/// InputError before anything is written when not.
bool check_output(const SweepOptions& o, const SweepPlan& plan, MPI_Comm world) {
  int exists = 0;
  rank0_check(world, [&] {
    const fs::path out(o.out);
    if (fs::is_directory(out)) throw InputError(o.out, "--out", "is a directory (expected a results file path, e.g. DIR/results.h5)");
    exists = fs::exists(out);
    if (exists && !o.restart)
      throw InputError(o.out, "--out", "exists; pass --restart to continue it (or choose another path)");
    if (!exists) {
      if (out.has_parent_path()) fs::create_directories(out.parent_path());
      return;
    }
    const sweep::ResultsInfo existing = sweep::inspect_results(o.out);
    if (existing.spec_hash != plan.spec.hash && existing.spec_hash == sweep::historical_rtol_hash(plan.spec))
      throw InputError(o.out, "/meta/spec_hash",
                       "is " + existing.spec_hash + ", the hash " + o.spec + " had when head frames defaulted to Newton rtol " +
                           fem::format_number(fem::kHistoricalHeadFrameRtol) + " (now " + fem::format_number(plan.spec.solver.rtol) +
                           ", hash " + plan.spec.hash + "): refusing to restart with another tolerance (file left untouched); "
                           "add [solver] rtol = " + fem::format_number(fem::kHistoricalHeadFrameRtol) +
                           " to the spec to continue this file");
    if (existing.spec_hash != plan.spec.hash)
      throw InputError(o.out, "/meta/spec_hash", "is " + existing.spec_hash + " but " + o.spec + " hashes to " +
                                                     plan.spec.hash + ": the file belongs to another sweep spec; refusing to restart (file left untouched)");
    if (existing.num_samples != plan.num_samples())
      throw InputError(o.out, "/meta/num_samples", "differs from the spec's sample count");
  });
  MPI_Bcast(&exists, 1, MPI_INT, 0, world);
  return exists;
}

// ---- rank groups -----------------------------------------------------------------------------

/// COMM_WORLD split into groups of k consecutive ranks; each solves one sample at a time.
struct GroupLayout {
  MPI_Comm comm = MPI_COMM_NULL;
  int index = 0, count = 1, size = 1, rank = 0;
  int world_rank = 0, world_size = 1;
  bool leader() const { return rank == 0; }
  GroupLayout(MPI_Comm world, int k) {
    MPI_Comm_rank(world, &world_rank);
    MPI_Comm_size(world, &world_size);
    index = world_rank / k;
    count = world_size / k;
    size = k;
    MPI_Comm_split(world, index, world_rank, &comm);
    MPI_Comm_rank(comm, &rank);
  }
  ~GroupLayout() { MPI_Comm_free(&comm); }
  GroupLayout(const GroupLayout&) = delete;
  GroupLayout& operator=(const GroupLayout&) = delete;
};

// ---- per-rank figures for summary.json ------------------------------------------------------

struct RankFigures {
  double samples_written = 0, failed = 0, abandoned = 0;
  double identities_prepared = 0, identities_loaded = 0;
  double compute_seconds = 0, evaluator_setup_seconds = 0, identity_build_seconds = 0, identity_load_seconds = 0;
  double hdf5_seconds = 0, hdf5_row_write_seconds = 0, hdf5_open_close_seconds = 0;
  double checkpoint_wait_seconds = 0, prepare_wait_seconds = 0, peak_rss_mb = 0;

  Json to_json() const {
    return {{"samples_written", samples_written}, {"failed", failed}, {"abandoned", abandoned},
            {"identities_prepared", identities_prepared}, {"identities_loaded", identities_loaded},
            {"compute_seconds", compute_seconds}, {"evaluator_setup_seconds", evaluator_setup_seconds},
            {"identity_build_seconds", identity_build_seconds}, {"identity_load_seconds", identity_load_seconds},
            {"hdf5_seconds", hdf5_seconds}, {"hdf5_row_write_seconds", hdf5_row_write_seconds},
            {"hdf5_open_close_seconds", hdf5_open_close_seconds},
            {"checkpoint_wait_seconds", checkpoint_wait_seconds}, {"prepare_wait_seconds", prepare_wait_seconds},
            {"peak_rss_mb", peak_rss_mb}};
  }
};

/// Every rank's figures, on rank 0 (empty elsewhere), as JSON objects with "rank" and "group".
Json gather_figures(const RankFigures& mine, const GroupLayout& g, MPI_Comm world) {
  Json j = mine.to_json();
  j["rank"] = g.world_rank;
  j["group"] = g.index;
  const std::string text = j.dump();
  int n = static_cast<int>(text.size());
  std::vector<int> sizes(g.world_size), offsets(g.world_size, 0);
  MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, world);
  for (int r = 1; r < g.world_size; ++r) offsets[r] = offsets[r - 1] + sizes[r - 1];
  std::vector<char> all(g.world_rank == 0 ? offsets.back() + sizes.back() : 0);
  MPI_Gatherv(text.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, world);
  Json out = Json::array();
  if (g.world_rank == 0)
    for (int r = 0; r < g.world_size; ++r) out.push_back(Json::parse(std::string(all.data() + offsets[r], sizes[r])));
  return out;
}

// ---- the results file ------------------------------------------------------------------------

struct RunRows {
  std::vector<long long> todo;      ///< first rows of the units to run, in the order to hand out
  std::vector<char> identity_done;  ///< per identity: its /identities row is written
  bool has_identities = false;      ///< the file has /identities (format >= 2)
};

/// Rank 0 creates the results file (or checks the existing one); every rank returns the units of
/// this slice still to run (a row of it pending, or failed with --retry-failed: a sequence is
/// redone from its first frame) and which identities the file already records.
RunRows rows_to_run(const SweepOptions& o, const SweepPlan& plan, const sweep::ResultsLayout& layout, bool exists,
                    MPI_Comm world) {
  std::vector<long long> todo;
  int has_identities = 0;
  std::vector<char> identity_done(plan.spec.identities.size(), 0);
  rank0_check(world, [&] {
    // A per-vertex material map of the spec's [local_materials] must fit the results' skin: exit 2
    // naming the map file and column before anything is written (every row would fail).
    fem::check_local_material_maps(plan.spec.effect_settings.local_materials, layout.num_vertices);
    sweep::ResultsInfo info;
    if (!exists) {
      sweep::create_results(o.out, plan.spec, plan.samples, layout);
      fs::path xmf(o.out);
      xmf.replace_extension(".xmf");
      sweep::write_xdmf(xmf.string(), fs::path(o.out).filename().string(), plan.num_samples(), layout.num_vertices,
                        layout.faces.rows());
      info = sweep::inspect_results(o.out);
    } else {
      info = sweep::inspect_results(o.out);
      if (info.num_vertices != layout.num_vertices)
        throw InputError(o.out, "/meta/num_vertices", "differs from this build's skin (" +
                                                          std::to_string(layout.num_vertices) + ")");
      sweep::check_same_physics(o.out, info, layout.physics_version, layout.physics_options, layout.template_version,
                                "this run computes",
                                "refusing to restart (file left untouched); run the sweep into a new file");
    }
    for (const sweep::WorkUnit& u : plan.units) {
      if (u.first_row < plan.first_row || u.first_row >= plan.last_row) continue;
      bool run = false;
      for (long long r = u.first_row; r < u.first_row + u.frames; ++r)
        run = run || info.status[r] == sweep::kPending || (o.retry_failed && info.status[r] == sweep::kFailed);
      if (run) todo.push_back(u.first_row);
    }
    if (o.reverse_order) std::reverse(todo.begin(), todo.end());
    has_identities = info.format_version >= 2 && info.identity_status.size() == identity_done.size();
    if (has_identities)
      for (std::size_t i = 0; i < identity_done.size(); ++i) identity_done[i] = info.identity_status[i] == 1;
  });
  RunRows rows;
  long long T = static_cast<long long>(todo.size());
  MPI_Bcast(&T, 1, MPI_LONG_LONG, 0, world);
  todo.resize(T);
  if (T) MPI_Bcast(todo.data(), static_cast<int>(T), MPI_LONG_LONG, 0, world);
  MPI_Bcast(&has_identities, 1, MPI_INT, 0, world);
  if (!identity_done.empty()) MPI_Bcast(identity_done.data(), static_cast<int>(identity_done.size()), MPI_CHAR, 0, world);
  rows.todo = std::move(todo);
  rows.has_identities = has_identities;
  rows.identity_done = std::move(identity_done);
  return rows;
}


// ---- identities --------------------------------------------------------------------------

/// Makes `identity` current on this group (all ranks of the group call it). Returns "" or the
/// reason it failed (the same on every rank of the group).
std::string prepare_on_group(sweep::SampleEvaluator& evaluator, const sweep::IdentitySpec& identity,
                             const std::string& cache_dir, const GroupLayout& g) {
  std::string error;
  try {
    evaluator.prepare_identity(identity, cache_dir);
  } catch (const std::exception& e) {
    error = std::string("identity ") + identity.name + ": " + e.what();
  }
  int ok = error.empty();
  MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, g.comm);
  if (!ok && error.empty()) error = "identity " + identity.name + ": preparation failed on another rank of the group";
  return error;
}

/// Makes the identity of the next sample current on a group. With an identity cache and an
/// evaluator that uses it, every identity is built once over all groups (IdentityBoard): the
/// group that claims it builds it into the cache, the others load it; a group that finds its
/// identity being built elsewhere builds another one the run still needs meanwhile, so
/// preparations overlap each other and the solves. Without a cache, each group prepares every
/// identity it meets. Construction and destruction are collective over the world.
class IdentityPreparer {
 public:
  IdentityPreparer(sweep::SampleEvaluator& evaluator, const SweepPlan& plan, RunRows& rows,
                   sweep::IdentityWriter* writer, const GroupLayout& g, MPI_Comm world, RankFigures& fig)
      : evaluator_(evaluator), plan_(plan), rows_(rows), writer_(writer), g_(g), fig_(fig),
        shared_(evaluator.caches_identities() && !plan.cache_dir.empty()),
        board_(world, static_cast<int>(plan.spec.identities.size())) {
    std::vector<char> seen(plan.spec.identities.size(), 0);
    for (long long r : rows.todo) {
      const int id = plan.samples[r].identity;
      if (!seen[id]) seen[id] = 1, needed_.push_back(id);
    }
  }

  /// Collective over the group; returns "" or why `identity` cannot be used.
  std::string make_current(int identity) {
    if (!shared_) {
      const std::string error = prepare_on_group(evaluator_, spec(identity), plan_.cache_dir, g_);
      if (error.empty()) record(identity);
      return error;
    }
    enum Action : int { kLoad, kBuild, kBuildOther, kWait, kRebuildFailed };
    Timer waited;
    while (true) {
      int action = kWait, other = -1;
      if (g_.leader()) {
        const IdentityBoard::State st = board_.state(identity);
        if (st == IdentityBoard::kReady) action = kLoad;
        else if (st == IdentityBoard::kFailed) action = kRebuildFailed;
        else if (st == IdentityBoard::kUnclaimed && board_.claim(identity)) action = kBuild;
        else if ((other = claim_another(identity)) >= 0) action = kBuildOther;
      }
      MPI_Bcast(&action, 1, MPI_INT, 0, g_.comm);
      MPI_Bcast(&other, 1, MPI_INT, 0, g_.comm);
      if (action == kLoad) {
        Timer t;
        const std::string error = prepare_on_group(evaluator_, spec(identity), plan_.cache_dir, g_);
        fig_.identity_load_seconds += t.seconds();
        fig_.identities_loaded += 1;
        return error;
      }
      if (action == kBuild) return build(identity);
      if (action == kRebuildFailed)  // its builder failed: fail here too, with the reason
        return prepare_on_group(evaluator_, spec(identity), plan_.cache_dir, g_);
      if (action == kBuildOther) {
        build(other);
        continue;
      }
      fig_.prepare_wait_seconds += waited.seconds();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      waited.reset();
    }
  }

 private:
  const sweep::IdentitySpec& spec(int identity) const { return plan_.spec.identities[identity]; }

  /// Leader: claims the first identity the run needs, other than `busy`, that nobody claimed.
  int claim_another(int busy) {
    for (int id : needed_)
      if (id != busy && board_.state(id) == IdentityBoard::kUnclaimed && board_.claim(id)) return id;
    return -1;
  }

  /// Builds `identity` into the cache on this group, records it, tells the board.
  std::string build(int identity) {
    Timer t;
    const std::string error = prepare_on_group(evaluator_, spec(identity), plan_.cache_dir, g_);
    if (error.empty()) record(identity);
    if (g_.leader()) {
      board_.finish(identity, error.empty() ? IdentityBoard::kReady : IdentityBoard::kFailed);
      log::all("identity %s %s in %.1f s (cache %s)", spec(identity).name.c_str(),
               error.empty() ? "prepared" : "FAILED", t.seconds(), plan_.cache_dir.c_str());
    }
    fig_.identity_build_seconds += t.seconds();
    fig_.identities_prepared += 1;
    return error;
  }

  /// Records the current identity's rig in /identities once (by the group's leader), unless the
  /// file already has it (another group may write the same row too: same bytes, harmless).
  void record(int identity) {
    if (!writer_ || rows_.identity_done[identity]) return;
    rows_.identity_done[identity] = 1;
    if (!g_.leader()) return;
    Timer t;
    writer_->write(identity, evaluator_.identity_rig());
    fig_.hdf5_seconds += t.seconds();
  }

  sweep::SampleEvaluator& evaluator_;
  const SweepPlan& plan_;
  RunRows& rows_;
  sweep::IdentityWriter* writer_;
  const GroupLayout& g_;
  RankFigures& fig_;
  bool shared_;
  IdentityBoard board_;
  std::vector<int> needed_;  ///< identities of the rows to run, in order of first need
};

// ---- one sample: solve with retries ------------------------------------------------------

enum class Outcome { kDone, kFailed, kAbandoned };

struct SampleOutcome {
  Outcome outcome = Outcome::kFailed;
  fem::SampleResult result;
  std::string reason;
  int tries = 0;
  double initial_step = 0;
};

fem::SolveControls first_try_controls(const sweep::SolverSpec& s) {
  fem::SolveControls c;
  c.initial_step = s.initial_step;
  c.min_step = s.min_step;
  c.rtol = s.rtol;
  c.atol = s.atol;
  c.max_newton = s.max_newton;
  return c;
}

bool all_finite(const RowMatX3d& m) { return m.size() > 0 && m.allFinite(); }

/// Why a converged-or-not state is no result: "non-finite positions" or "not converged (REASON)".
std::string no_result_reason(const fem::SolveStats& st) {
  if (st.converged) return "non-finite positions";
  return "not converged (" + (st.snes_reason.empty() ? std::string("no reason") : st.snes_reason) + ")";
}

/// After a try that gave no result: 0 to try again with a halved initial step (tries left and the
/// step stays >= min_step), 2 failed, 3 abandoned (a stop signal: the row stays pending).
int retry_verdict(int tries, const sweep::SolverSpec& solver, const fem::SolveControls& controls) {
  const bool more = tries <= solver.retries && controls.initial_step / 2 >= controls.min_step;
  if (!more) return 2;
  return stop_signal() ? 3 : 0;
}

/// Solves `sample`, retrying with halved initial load steps (spec.solver.retries more tries,
/// not below min_step); a stop signal between tries abandons the sample. The group's leader
/// decides (the result lives there); every rank of the group returns the same outcome.
SampleOutcome solve_with_retries(sweep::SampleEvaluator& evaluator, const sweep::Sample& sample,
                                 const sweep::SolverSpec& solver, const GroupLayout& g) {
  SampleOutcome out;
  fem::SolveControls controls = first_try_controls(solver);
  int verdict = 0;  // 0 try again, 1 done, 2 failed, 3 abandoned
  while (verdict == 0) {
    ++out.tries;
    out.initial_step = controls.initial_step;
    int ok = 1;
    try {
      out.result = evaluator.evaluate(sample, controls);
    } catch (const std::exception& e) {
      ok = 0;
      out.reason = e.what();
    }
    if (g.leader()) {
      const auto& st = out.result.stats;
      if (ok && st.converged && all_finite(out.result.skin)) verdict = 1;
      else if (ok) out.reason = no_result_reason(st);
      if (verdict == 0) verdict = retry_verdict(out.tries, solver, controls);
    }
    MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, g.comm);
    MPI_Bcast(&verdict, 1, MPI_INT, 0, g.comm);
    if (verdict == 0) controls.initial_step /= 2;
  }
  out.outcome = verdict == 1 ? Outcome::kDone : verdict == 2 ? Outcome::kFailed : Outcome::kAbandoned;
  // A done row keeps the reason of an earlier failed try (why it needed retries), else SNES's.
  if (out.outcome == Outcome::kDone && out.reason.empty()) out.reason = out.result.stats.snes_reason;
  if (out.outcome == Outcome::kFailed && out.tries > 1)
    out.reason = "after " + std::to_string(out.tries) + " tries: " + out.reason;
  return out;
}

/// A sequence unit's outcome: per frame a result, and where it failed.
struct SequenceOutcome {
  Outcome outcome = Outcome::kFailed;
  std::vector<fem::SampleResult> results;  ///< frames solved (up to the failed one) on the last try
  int failed_frame = -1;                   ///< first frame that did not converge or is not finite
  std::string reason;                      ///< the failed frame's reason (kFailed), or an earlier try's
  int tries = 0;
  double initial_step = 0;
};

/// Solves the frames of one sequence unit in order, from its first frame (evaluate_sequence);
/// a frame that fails retries the whole sequence with a halved initial load step, as
/// solve_with_retries a sample; a stop signal between tries abandons the unit (it stays pending).
SequenceOutcome solve_sequence_with_retries(sweep::SampleEvaluator& evaluator, const std::vector<const sweep::Sample*>& frames,
                                            const sweep::SolverSpec& solver, const GroupLayout& g) {
  SequenceOutcome out;
  fem::SolveControls controls = first_try_controls(solver);
  int verdict = 0;  // 0 try again, 1 done, 2 failed, 3 abandoned
  while (verdict == 0) {
    ++out.tries;
    out.initial_step = controls.initial_step;
    out.failed_frame = -1;
    int ok = 1;
    std::string error;
    try {
      out.results = evaluator.evaluate_sequence(frames, controls);
    } catch (const std::exception& e) {
      ok = 0;
      error = e.what();
    }
    if (g.leader()) {
      std::string why;
      if (!ok) {  // an exception: nothing of this try is usable
        out.results.clear();
        out.failed_frame = 0;
        why = error;
      }
      for (std::size_t f = 0; ok && f < frames.size() && out.failed_frame < 0; ++f) {
        if (f >= out.results.size()) {
          out.failed_frame = static_cast<int>(f);
          why = "not solved";
          break;
        }
        const auto& st = out.results[f].stats;
        if (st.converged && all_finite(out.results[f].skin)) continue;
        out.failed_frame = static_cast<int>(f);
        why = no_result_reason(st);
      }
      if (out.failed_frame < 0) verdict = 1;
      else {
        out.reason = "frame " + std::to_string(out.failed_frame) + ": " + why;
        verdict = retry_verdict(out.tries, solver, controls);
      }
    }
    MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, g.comm);
    MPI_Bcast(&verdict, 1, MPI_INT, 0, g.comm);
    if (verdict == 0) controls.initial_step /= 2;
  }
  out.outcome = verdict == 1 ? Outcome::kDone : verdict == 2 ? Outcome::kFailed : Outcome::kAbandoned;
  if (out.outcome == Outcome::kFailed && out.tries > 1)
    out.reason = "after " + std::to_string(out.tries) + " tries: " + out.reason;
  return out;
}

// ---- checkpoints -------------------------------------------------------------------------

/// Collective flushes at positions C, 2C, ... < T of the work counter. A rank that draws position
/// p first joins every checkpoint <= p, so all ranks flush equally often and a checkpoint covers
/// every row handed out before it.
class Checkpoints {
 public:
  Checkpoints(hid_t file, MPI_Comm world, long long every, long long total)
      : file_(file), world_(world), every_(every), total_(total), next_(every) {}
  void before_position(long long p, RankFigures& fig) {
    while (next_ < total_ && next_ <= p) {
      flush(fig);
      next_ += every_;
      ++count_;
    }
  }
  /// The last flush (collective), after the loop.
  void final(RankFigures& fig) { flush(fig); }
  int count() const { return count_; }

 private:
  void flush(RankFigures& fig) {
    // Waiting for the other groups to finish their current sample is load imbalance, not I/O.
    Timer w;
    MPI_Barrier(world_);
    fig.checkpoint_wait_seconds += w.seconds();
    Timer f;
    h5::check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "checkpoint flush");
    fig.hdf5_seconds += f.seconds();
  }
  hid_t file_;
  MPI_Comm world_;
  long long every_, total_, next_;
  int count_ = 0;
};

// ---- the work loop -------------------------------------------------------------------------

struct LoopTotals {
  long long done = 0, failed = 0;
  double seconds = 0;
  int checkpoints = 0;
};

/// One row of a finished unit, as the leader writes it.
struct UnitRow {
  long long row = 0;
  bool done = false;
  const fem::SampleResult* result = nullptr;  ///< into the unit's outcome (an empty one for rows not solved)
  std::string reason;
  int tries = 1;
  double initial_step = 0;
};

/// Keeps the outcomes the rows of the last unit point into.
struct UnitStore {
  SampleOutcome sample;
  SequenceOutcome sequence;
  fem::SampleResult none;  ///< frames after a failed one: no positions
};

/// An expression's unit: one sample, solved with retries. Empty when abandoned (stays pending).
std::vector<UnitRow> solve_sample_unit(sweep::SampleEvaluator& evaluator, const sweep::Sample& sample,
                                       const SweepPlan& plan, const std::string& identity_error, const GroupLayout& g,
                                       UnitStore& store) {
  SampleOutcome& s = store.sample;
  s = SampleOutcome{};
  if (identity_error.empty()) {
    s = solve_with_retries(evaluator, sample, plan.spec.solver, g);
  } else {
    s.outcome = Outcome::kFailed;
    s.reason = identity_error;
  }
  if (s.outcome == Outcome::kAbandoned) return {};
  return {{sample.row, s.outcome == Outcome::kDone, &s.result, s.reason, s.tries, s.initial_step}};
}

/// A sequence's unit: its frames from the first, with retries of the whole sequence. Frames
/// before a failed one are done, the failed one records why, later ones that they were not run.
/// Empty when abandoned (the unit stays pending).
std::vector<UnitRow> solve_sequence_unit(sweep::SampleEvaluator& evaluator, const sweep::Sample& first,
                                         const SweepPlan& plan, const std::string& identity_error, const GroupLayout& g,
                                         UnitStore& store) {
  std::vector<const sweep::Sample*> frames;
  for (int f = 0; f < first.frames; ++f) frames.push_back(&plan.samples[first.row + f]);
  SequenceOutcome& s = store.sequence;
  s = SequenceOutcome{};
  if (identity_error.empty()) {
    s = solve_sequence_with_retries(evaluator, frames, plan.spec.solver, g);
  } else {
    s.outcome = Outcome::kFailed;
    s.failed_frame = 0;
    s.reason = identity_error;
  }
  if (s.outcome == Outcome::kAbandoned) return {};
  std::vector<UnitRow> rows;
  for (int f = 0; f < first.frames; ++f) {
    UnitRow u;
    u.row = first.row + f;
    u.tries = s.tries;
    u.initial_step = s.initial_step;
    const bool before_failure = s.outcome == Outcome::kDone || f < s.failed_frame;
    u.done = before_failure;
    u.result = f < static_cast<int>(s.results.size()) ? &s.results[f] : &store.none;
    if (u.done) u.reason = s.results[f].stats.snes_reason;
    else if (f == s.failed_frame) u.reason = s.reason;
    else u.reason = "not run: frame " + std::to_string(s.failed_frame) + " of the sequence failed";
    if (!u.done && f != s.failed_frame) u.result = &store.none;
    rows.push_back(std::move(u));
  }
  return rows;
}

/// Hands out the rows of `todo` (dynamic: whichever group is free takes the next one), solves
/// them, writes each done or failed row (group leaders), checkpoints, and reports progress on
/// rank 0. Collective over `world`; returns this rank's counts.
LoopTotals run_samples(sweep::SampleEvaluator& evaluator, const SweepPlan& plan, RunRows& rows,
                       sweep::IdentityWriter* identity_writer, const SweepOptions& o, const GroupLayout& g,
                       hid_t file, MPI_Comm world, RankFigures& fig) {
  const std::vector<long long>& todo = rows.todo;
  const long long T = static_cast<long long>(todo.size());
  sweep::RowWriter writer(file);
  WorkQueue queue(world, T);
  Checkpoints checkpoints(file, world, o.checkpoint_every, T);
  IdentityPreparer identities(evaluator, plan, rows, identity_writer, g, world, fig);
  LoopTotals totals;
  int current_identity = -1;
  std::string identity_error;
  UnitStore store;
  Timer progress_timer;
  const Timer loop_timer;
  while (true) {
    long long p = 0;
    if (g.leader()) {
      if (stop_signal()) queue.stop();
      p = queue.next();
    }
    MPI_Bcast(&p, 1, MPI_LONG_LONG, 0, g.comm);
    checkpoints.before_position(p, fig);
    if (p >= T) break;
    const sweep::Sample& sample = plan.samples[todo[p]];

    if (sample.identity != current_identity) {
      identity_error = identities.make_current(sample.identity);
      if (!identity_error.empty() && g.leader()) log::all("%s", identity_error.c_str());
      current_identity = sample.identity;
    }

    Timer st;
    const std::vector<UnitRow> unit = sample.frames == 1 ? solve_sample_unit(evaluator, sample, plan, identity_error, g, store)
                                                         : solve_sequence_unit(evaluator, sample, plan, identity_error, g, store);
    const double seconds = st.seconds();
    fig.compute_seconds += seconds;

    const bool abandoned = unit.empty();
    if (g.leader() && abandoned) fig.abandoned += 1;  // stays pending
    if (g.leader() && !abandoned) {
      bool any_failed = false;
      Timer wt;
      for (const UnitRow& u : unit) {
        sweep::RowInfo info;
        info.tries = u.tries;
        info.initial_step = u.initial_step;
        info.group = g.index;
        info.rank = g.world_rank;
        info.wall_seconds = seconds / static_cast<double>(unit.size());  // a sequence's time, shared by its frames
        const bool done = u.done;
        const fem::SampleResult& r = *u.result;
        writer.write(u.row, r.skin, r.linear, sweep::stats_row(r.stats, info), u.reason, done ? sweep::kDone : sweep::kFailed);
        fig.samples_written += 1;
        fig.failed += !done;
        totals.done += done;
        totals.failed += !done;
        any_failed = any_failed || !done;
      }
      fig.hdf5_seconds += wt.seconds();
      fig.hdf5_row_write_seconds += wt.seconds();
      queue.count_finished(any_failed);
    }
    if (g.world_rank == 0 && progress_timer.seconds() >= o.progress_seconds) {
      progress_timer.reset();
      const auto pr = queue.progress();
      const double rate = pr.finished / std::max(loop_timer.seconds(), 1e-9);
      log::info("progress: %lld/%lld done (%lld failed), %.3g %s/s, ETA %s", (long long)pr.finished, T,
                (long long)pr.failed, rate, plan.spec.sequences.empty() ? "samples" : "units",
                format_eta((T - pr.finished) / rate).c_str());
    }
  }
  checkpoints.final(fig);
  totals.checkpoints = checkpoints.count();
  totals.seconds = loop_timer.seconds();
  return totals;  // the queue's window and the row writer's datasets close here (collective)
}

// ---- summary ---------------------------------------------------------------------------------

/// Failed rows of the slice with their reasons (the first `limit`), read from the results file.
Json failed_rows(const std::string& path, const sweep::ResultsInfo& info, long long first, long long last,
                 std::size_t limit) {
  Json failures = Json::array();
  if (info.count(sweep::kFailed) == 0) return failures;
  h5::Handle f = h5::open_file(path, false);
  h5::Handle ds(H5Dopen2(f, "samples/reason", H5P_DEFAULT));
  h5::Handle type(H5Dget_type(ds));
  const std::size_t N = static_cast<std::size_t>(info.num_samples);
  std::vector<char> text(N * sweep::kReasonLength);
  if (N) h5::check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), "read /samples/reason");
  for (long long r = first; r < last && failures.size() < limit; ++r)
    if (info.status[r] == sweep::kFailed) {
      const char* s = text.data() + r * sweep::kReasonLength;
      failures.push_back({{"row", r}, {"reason", std::string(s, strnlen(s, sweep::kReasonLength))}});
    }
  return failures;
}

/// The exit code of a finished run from the slice's row counts (see driver.hpp).
int exit_code(long long pending, long long failed, bool signaled, bool allow_failures) {
  if (pending > 0) return signaled ? kExitRequeue : kExitFailure;
  if (failed > 0 && !allow_failures) return kExitSamplesFailed;
  return kExitOk;
}

struct RunFacts {
  bool restart = false;
  long long todo_at_start = 0;
  LoopTotals totals;
  double wall_seconds = 0;
  bool signaled = false;
  std::string evaluator;
};

/// Rank 0: summary.json of the run (beside the results file; also the folder's summary.json
/// for a whole run). Returns the exit code.
int write_summary(const SweepOptions& o, const SweepPlan& plan, const RunFacts& run, const Json& per_rank, int ranks) {
  const sweep::ResultsInfo after = sweep::inspect_results(o.out);
  long long pending = 0, done = 0, failed = 0;
  for (long long r = plan.first_row; r < plan.last_row; ++r) {
    pending += after.status[r] == sweep::kPending;
    done += after.status[r] == sweep::kDone;
    failed += after.status[r] == sweep::kFailed;
  }
  const int code = exit_code(pending, failed, run.signaled, o.allow_failures);
  auto sum = [&](const char* key) {
    double s = 0;
    for (const auto& r : per_rank) s += r[key].get<double>();
    return s;
  };
  double rss = 0;
  for (const auto& r : per_rank) rss = std::max(rss, r["peak_rss_mb"].get<double>());
  const double finished = sum("samples_written");
  const double wall = run.wall_seconds;
  Json j;
  j["command"] = "sweep";
  j["spec"] = o.spec;
  j["spec_name"] = plan.spec.name;
  j["spec_hash"] = plan.spec.hash;
  j["newton_rtol"] = plan.spec.solver.rtol;
  j["mouth_cut"] = plan.spec.mouth_cut;
  j["out"] = o.out;
  j["evaluator"] = run.evaluator;
  j["ranks"] = ranks;
  j["ranks_per_sample"] = o.ranks_per_sample;
  j["groups"] = ranks / o.ranks_per_sample;
  j["slice"] = o.slice;
  j["rows"] = {plan.first_row, plan.last_row};
  j["restart"] = run.restart;
  j["identity_cache"] = plan.cache_dir;
  j["samples_total"] = plan.num_samples();
  j["samples_in_slice"] = plan.last_row - plan.first_row;
  j["todo_at_start"] = run.todo_at_start;
  j["finished_this_run"] = finished;
  j["done_this_run"] = finished - sum("failed");
  j["failed_this_run"] = sum("failed");
  j["status"] = {{"done", done}, {"failed", failed}, {"pending", pending}};
  j["checkpoints"] = run.totals.checkpoints;
  j["wall_seconds"] = wall;
  j["loop_seconds"] = run.totals.seconds;
  j["samples_per_second"] = finished / std::max(run.totals.seconds, 1e-9);  // rows (a sequence: one per frame)
  j["rows_per_second"] = j["samples_per_second"];
  j["sequences"] = plan.spec.sequences.size();
  j["units_total"] = plan.units.size();
  // Where the time went, summed over ranks: evaluator set-up (e.g. the template), identity
  // builds (fit + activation, once per identity), loads of prepared identities, solves, I/O.
  j["evaluator_setup_seconds"] = sum("evaluator_setup_seconds");
  j["identity_build_seconds"] = sum("identity_build_seconds");
  j["identity_load_seconds"] = sum("identity_load_seconds");
  j["identities_prepared"] = sum("identities_prepared");
  j["prepare_wait_seconds"] = sum("prepare_wait_seconds");
  j["compute_seconds"] = sum("compute_seconds");
  j["hdf5_seconds"] = sum("hdf5_seconds");
  j["hdf5_fraction"] = sum("hdf5_seconds") / std::max(wall * ranks, 1e-9);
  j["checkpoint_wait_seconds"] = sum("checkpoint_wait_seconds");
  j["peak_rss_mb_max"] = rss;
  j["per_rank"] = per_rank;
  j["failures"] = failed_rows(o.out, after, plan.first_row, plan.last_row, 200);
  j["stopped_by_signal"] = run.signaled;
  j["allow_failures"] = o.allow_failures;
  j["exit_code"] = code;
  write_json_atomic(summary_path(o.out), j);
  if (plan.first_row == 0 && plan.last_row == plan.num_samples())  // a whole run: the folder's summary.json too
    write_json_atomic((fs::path(o.out).parent_path() / "summary.json").string(), j);
  const char* verdict = code == kExitOk ? (failed ? "complete (failures allowed)" : "complete")
                        : code == kExitSamplesFailed ? "complete with failed samples (exit 3)"
                        : code == kExitRequeue       ? "interrupted (exit 75: requeue)"
                                                     : "incomplete";
  log::info("sweep %s: %lld done, %lld failed, %lld pending in rows %lld..%lld; %.3g samples/s, HDF5 %.2f%% of "
            "wall time; summary %s", verdict, done, failed, pending, plan.first_row, plan.last_row,
            finished / std::max(run.totals.seconds, 1e-9), 100.0 * j["hdf5_fraction"].get<double>(),
            summary_path(o.out).c_str());
  return code;
}

}  // namespace

int run_sweep(const SweepOptions& o, const sweep::EvaluatorFactory& make_evaluator, MPI_Comm world) {
  Timer wall;
  install_stop_signals();
  int world_size = 1;
  MPI_Comm_size(world, &world_size);
  const SweepPlan plan = plan_sweep(o, world_size);
  RunFacts run;
  run.restart = check_output(o, plan, world);

  const GroupLayout g(world, o.ranks_per_sample);
  const auto& spec = plan.spec;
  int materials = 0;
  for (const auto& smp : plan.samples) materials = std::max(materials, smp.material + 1);
  std::size_t sequence_frames = 0;
  for (const auto& q : spec.sequences) sequence_frames += q.weights.size();
  log::info("sweep %s (hash %s): %lld samples (%zu identities x (%zu expressions + %zu sequences of %zu frames) x %d "
            "materials; %zu units), rows %lld..%lld, %d ranks in %d groups of %d", spec.name.c_str(), spec.hash.c_str(),
            plan.num_samples(), spec.identities.size(), spec.expressions.size(), spec.sequences.size(), sequence_frames,
            materials, plan.units.size(), plan.first_row, plan.last_row, world_size, g.count, g.size);

  RankFigures fig;
  Timer t;
  std::unique_ptr<sweep::SampleEvaluator> evaluator = make_evaluator(spec, g.comm);
  evaluator->use_cache_dir(identity_cache_dir(o));
  const sweep::ResultsLayout layout = evaluator->layout();
  run.evaluator = layout.evaluator;
  fig.evaluator_setup_seconds = t.seconds();

  t.reset();
  RunRows rows = rows_to_run(o, plan, layout, run.restart, world);
  run.todo_at_start = static_cast<long long>(rows.todo.size());
  if (run.restart) log::info("restart: %lld of %lld rows in this slice still to do", run.todo_at_start, plan.last_row - plan.first_row);
  Timer ot;
  h5::Handle file = open_parallel(o.out, world, false);
  fig.hdf5_open_close_seconds += ot.seconds();
  fig.hdf5_seconds += t.seconds();

  auto identity_writer = rows.has_identities ? std::make_unique<sweep::IdentityWriter>(file) : nullptr;
  run.totals = run_samples(*evaluator, plan, rows, identity_writer.get(), o, g, file, world, fig);

  Timer ct;
  identity_writer.reset();  // collective: closes its datasets
  file.reset();
  fig.hdf5_open_close_seconds += ct.seconds();
  fig.hdf5_seconds += ct.seconds();
  int signaled = stop_signal();
  MPI_Allreduce(MPI_IN_PLACE, &signaled, 1, MPI_INT, MPI_MAX, world);
  run.signaled = signaled;
  fig.peak_rss_mb = peak_rss_mb();
  const Json per_rank = gather_figures(fig, g, world);

  int code = kExitOk;
  if (g.world_rank == 0) {
    run.wall_seconds = wall.seconds();
    code = write_summary(o, plan, run, per_rank, world_size);
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, world);
  return code;
}

}  // namespace softdeca::mpi
