// The MPI sweep driver on 2 ranks with the analytic test evaluator: groups of 1 and 2 agree
// bitwise, failures and retries are recorded (and the exit code says so), a signal-interrupted
// run restarts to the same file, restarts from another spec are refused, slices merge to the
// single-run file, rows handed out in reverse give the same file, and cached identities are
// built once over all groups. Every test makes what it compares against (reference()), so the
// tests may run alone or in any order.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include "analytic_evaluator.hpp"
#include "core/error.hpp"
#include "mpi/driver.hpp"
#include "mpi/signals.hpp"
#include "sweep/results.hpp"

using namespace softdeca;
namespace fs = std::filesystem;

namespace {
const std::string kTiny = std::string(SOFTDECA_SOURCE_DIR) + "/inputs/sweeps/tiny.toml";

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

/// A folder both ranks agree on.
std::string shared_dir() {
  static std::string dir;
  if (!dir.empty()) return dir;
  char buf[512] = {};
  if (world_rank() == 0) {
    std::snprintf(buf, sizeof buf, "%s/softdeca_driver_%d", fs::temp_directory_path().c_str(), ::getpid());
    fs::remove_all(buf);
    fs::create_directories(buf);
  }
  MPI_Bcast(buf, sizeof buf, MPI_CHAR, 0, MPI_COMM_WORLD);
  dir = buf;
  return dir;
}

struct RemoveSharedDir : ::testing::Environment {
  void TearDown() override {
    if (world_rank() == 0) fs::remove_all(shared_dir());
  }
};
[[maybe_unused]] ::testing::Environment* const g_cleanup = ::testing::AddGlobalTestEnvironment(new RemoveSharedDir);

struct RunExtras {
  bool allow_failures = true;  ///< the exit-code test turns this off
  bool reverse_order = false;
  std::string cache_dir = "none";
};

int run(const std::string& out, int k, bool restart, sweep::testing::AnalyticOptions a = {},
        const std::string& spec = kTiny, const std::string& slice = "0/1", bool retry_failed = false,
        int fail_every = 11, const RunExtras& extras = {}) {
  mpi::clear_stop();
  mpi::SweepOptions o;
  o.allow_failures = extras.allow_failures;
  o.reverse_order = extras.reverse_order;
  o.cache_dir = extras.cache_dir;
  o.spec = spec;
  o.out = shared_dir() + "/" + out;
  o.ranks_per_sample = k;
  o.restart = restart;
  o.retry_failed = retry_failed;
  o.checkpoint_every = 5;
  o.slice = slice;
  a.retry_every = 5;
  a.fail_every = fail_every;
  const int code = mpi::run_sweep(o, [&](const sweep::SweepSpec& s, MPI_Comm g) {
    return sweep::testing::make_analytic_evaluator(s, g, a);
  });
  mpi::clear_stop();
  return code;
}

/// All of a float dataset (rank 0 only).
std::vector<float> read_f32(const std::string& out, const char* name) {
  const std::string path = shared_dir() + "/" + out;
  h5::Handle f = h5::open_file(path, false);
  h5::Handle ds(H5Dopen2(f, name, H5P_DEFAULT));
  h5::Handle space(H5Dget_space(ds));
  std::vector<float> v(H5Sget_simple_extent_npoints(space));
  EXPECT_GE(H5Dread(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  return v;
}

/// Bitwise equality of the result datasets (NaN rows compare by bits too).
void expect_same_results(const std::string& a, const std::string& b) {
  if (world_rank() != 0) return;
  for (const char* name : {"samples/positions", "samples/linear"}) {
    const auto x = read_f32(a, name), y = read_f32(b, name);
    ASSERT_EQ(x.size(), y.size());
    EXPECT_EQ(0, std::memcmp(x.data(), y.data(), x.size() * sizeof(float))) << name << ": " << a << " vs " << b;
  }
  EXPECT_EQ(sweep::inspect_results(shared_dir() + "/" + a).status, sweep::inspect_results(shared_dir() + "/" + b).status);
}

/// "full.h5": the uninterrupted run on groups of 1 that the other tests compare against
/// (made once, by whichever test needs it first; collective).
const std::string& reference() {
  static const std::string name = "full.h5";
  static bool made = false;
  if (!made) {
    EXPECT_EQ(run(name, 1, false), kExitOk);
    made = true;
  }
  return name;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
}  // namespace

TEST(SweepDriver, CompleteRunRecordsFailuresAndRetries) {
  reference();
  if (world_rank() != 0) return;
  const auto info = sweep::inspect_results(shared_dir() + "/full.h5");
  EXPECT_EQ(info.count(sweep::kPending), 0);
  long long expect_failed = 0;
  for (long long r = 0; r < info.num_samples; ++r) {
    expect_failed += r % 11 == 2;
    EXPECT_EQ(info.status[r], r % 11 == 2 ? sweep::kFailed : sweep::kDone) << "row " << r;
  }
  EXPECT_EQ(info.count(sweep::kFailed), expect_failed);
  // Rows r % 5 == 1 converge on the third try (0.25 -> 0.125 -> 0.0625); failures use all 4.
  h5::Handle f = h5::open_file(shared_dir() + "/full.h5", false);
  const auto stats = h5::read_matrix_d(f, "samples/stats", "");
  const auto& cols = sweep::stats_columns();
  const int tries = static_cast<int>(std::find(cols.begin(), cols.end(), "tries") - cols.begin());
  const int group = static_cast<int>(std::find(cols.begin(), cols.end(), "group") - cols.begin());
  EXPECT_EQ(stats(1, tries), 3);
  EXPECT_EQ(stats(6, tries), 3);
  EXPECT_EQ(stats(0, tries), 1);
  EXPECT_EQ(stats(2, tries), 4);
  // Both groups took work (dynamic distribution).
  std::set<int> groups;
  for (int r = 0; r < stats.rows(); ++r) groups.insert(static_cast<int>(stats(r, group)));
  EXPECT_EQ(groups.size(), 2u);
  const Json summary = read_json(mpi::summary_path(shared_dir() + "/full.h5"));
  EXPECT_EQ(summary["status"]["done"].get<long long>(), info.num_samples - expect_failed);
  EXPECT_EQ(summary["failures"].size(), static_cast<std::size_t>(expect_failed));
  EXPECT_TRUE(fs::exists(shared_dir() + "/full.xmf"));
  EXPECT_EQ(summary["exit_code"].get<int>(), kExitOk);  // failures allowed
  // Since format 2 every identity's rig is recorded, and linear(w) = neutral + sum_s w_s deltas_s
  // reproduces /samples/linear of a done row (format 3 added the sequence columns).
  EXPECT_EQ(info.format_version, sweep::kResultsFormatVersion);
  EXPECT_EQ(info.format_version, 3);
  EXPECT_EQ(info.identity_status, std::vector<std::int8_t>(2, 1));
  const auto neutral = read_f32("full.h5", "identities/neutral");
  const auto deltas = read_f32("full.h5", "identities/deltas");
  const auto linear = read_f32("full.h5", "samples/linear");
  const auto weights = h5::read_matrix_d(f, "samples/weights", "");
  const auto identity = h5::read_matrix_i(f, "samples/identity", "");
  const std::size_t n = neutral.size() / 2;
  ASSERT_EQ(deltas.size(), 2 * 52 * n);
  for (long long r : {3LL, 30LL}) {
    ASSERT_EQ(info.status[r], sweep::kDone);
    const std::size_t id = static_cast<std::size_t>(identity(r, 0));
    double worst = 0;
    for (std::size_t k = 0; k < n; ++k) {
      double x = neutral[id * n + k];
      for (int sh = 0; sh < 52; ++sh) x += weights(r, sh) * deltas[(id * 52 + sh) * n + k];
      worst = std::max(worst, std::abs(x - linear[r * n + k]));
    }
    EXPECT_LT(worst, 1e-3) << "row " << r;  // float32 storage of neutral and deltas
  }
}

// A run that finished with failed rows exits 3 unless failures are allowed; the summary says so.
TEST(SweepDriver, FailedRowsGiveExitCodeThree) {
  RunExtras strict;
  strict.allow_failures = false;
  EXPECT_EQ(run("strict.h5", 1, false, {}, kTiny, "0/1", false, 11, strict), kExitSamplesFailed);
  if (world_rank() == 0)
    EXPECT_EQ(read_json(mpi::summary_path(shared_dir() + "/strict.h5"))["exit_code"].get<int>(), kExitSamplesFailed);
  // Without failing rows the same strict run exits 0.
  EXPECT_EQ(run("strict-ok.h5", 1, false, {}, kTiny, "0/1", false, 0, strict), kExitOk);
}

// Rows handed out last first (other groups, other predecessors per process): the same file.
TEST(SweepDriver, ReverseOrderGivesTheSameRows) {
  RunExtras reversed;
  reversed.reverse_order = true;
  ASSERT_EQ(run("reverse.h5", 1, false, {}, kTiny, "0/1", false, 11, reversed), kExitOk);
  expect_same_results(reference(), "reverse.h5");
}

// With an identity cache each identity is built once over all groups (here 2 groups, 2
// identities); the rows equal the uncached run's.
TEST(SweepDriver, CachedIdentitiesAreBuiltOnceOverAllGroups) {
  sweep::testing::AnalyticOptions a;
  a.cache_identities = true;
  RunExtras cached;
  cached.cache_dir = shared_dir() + "/identity-cache";
  const int before = sweep::testing::identity_builds();
  ASSERT_EQ(run("cached.h5", 1, false, a, kTiny, "0/1", false, 11, cached), kExitOk);
  int builds = sweep::testing::identity_builds() - before;
  MPI_Allreduce(MPI_IN_PLACE, &builds, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(builds, 2);
  expect_same_results(reference(), "cached.h5");
  if (world_rank() == 0) {
    const Json s = read_json(mpi::summary_path(shared_dir() + "/cached.h5"));
    EXPECT_EQ(s["identities_prepared"].get<double>(), 2.0);
  }
  // A second run finds both in the cache and builds nothing.
  const int again = sweep::testing::identity_builds();
  ASSERT_EQ(run("cached2.h5", 1, false, a, kTiny, "0/1", false, 11, cached), kExitOk);
  int rebuilt = sweep::testing::identity_builds() - again;
  MPI_Allreduce(MPI_IN_PLACE, &rebuilt, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(rebuilt, 0);
}

// Failed rows stay failed on a plain --restart; --retry-failed runs them again (here with an
// evaluator that no longer fails them, as after a fix) and leaves the done rows as they were.
TEST(SweepDriver, RetryFailedRerunsOnlyTheFailedRows) {
  ASSERT_EQ(run("retry.h5", 1, false), kExitOk);
  const std::string path = shared_dir() + "/retry.h5";
  ASSERT_EQ(run("retry.h5", 1, true), kExitOk);
  long long failed_before = 0;
  if (world_rank() == 0) {
    failed_before = sweep::inspect_results(path).count(sweep::kFailed);
    EXPECT_GT(failed_before, 0);
    EXPECT_EQ(read_json(mpi::summary_path(path))["todo_at_start"].get<long long>(), 0);
  }
  const std::vector<float> before = world_rank() == 0 ? read_f32("retry.h5", "samples/positions") : std::vector<float>{};
  ASSERT_EQ(run("retry.h5", 1, true, {}, kTiny, "0/1", true, 0), kExitOk);
  if (world_rank() != 0) return;
  const auto info = sweep::inspect_results(path);
  EXPECT_EQ(info.count(sweep::kFailed), 0);
  EXPECT_EQ(info.count(sweep::kPending), 0);
  EXPECT_EQ(read_json(mpi::summary_path(path))["todo_at_start"].get<long long>(), failed_before);
  const std::vector<float> after = read_f32("retry.h5", "samples/positions");
  ASSERT_EQ(before.size(), after.size());
  const std::size_t per_row = after.size() / info.num_samples;
  for (long long r = 0; r < info.num_samples; ++r)
    if (r % 11 != 2)
      EXPECT_EQ(0, std::memcmp(before.data() + r * per_row, after.data() + r * per_row, per_row * sizeof(float))) << "row " << r;
  // The whole run also wrote the folder's summary.json.
  EXPECT_TRUE(fs::exists(shared_dir() + "/summary.json"));
}

TEST(SweepDriver, GroupOfTwoRanksGivesTheSameRows) {
  ASSERT_EQ(run("k2.h5", 2, false), kExitOk);
  expect_same_results(reference(), "k2.h5");
}

TEST(SweepDriver, InterruptedRunRestartsToTheSameFile) {
  sweep::testing::AnalyticOptions a;
  a.stop_after = 4;  // SIGUSR1 to itself on the 5th evaluation of each rank
  ASSERT_EQ(run("int.h5", 1, false, a), kExitRequeue);
  long long done_before = 0;
  if (world_rank() == 0) {
    const auto info = sweep::inspect_results(shared_dir() + "/int.h5");
    done_before = info.count(sweep::kDone) + info.count(sweep::kFailed);
    EXPECT_GT(done_before, 0);
    EXPECT_GT(info.count(sweep::kPending), 0);
    EXPECT_EQ(read_json(mpi::summary_path(shared_dir() + "/int.h5"))["exit_code"].get<int>(), kExitRequeue);
  }
  ASSERT_EQ(run("int.h5", 1, true), kExitOk);
  expect_same_results(reference(), "int.h5");
  if (world_rank() == 0) {
    const Json s = read_json(mpi::summary_path(shared_dir() + "/int.h5"));
    EXPECT_TRUE(s["restart"].get<bool>());
    EXPECT_EQ(s["todo_at_start"].get<long long>() + done_before, s["samples_total"].get<long long>());
  }
}

TEST(SweepDriver, RestartRefusesAnotherSpecAndExistingFiles) {
  reference();
  const std::string other = shared_dir() + "/other.toml";
  if (world_rank() == 0) {
    std::string text = file_bytes(kTiny);
    text.replace(text.find("seed = 11"), 9, "seed = 12");
    std::ofstream(other) << text;
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const std::string before = world_rank() == 0 ? file_bytes(shared_dir() + "/full.h5") : "";
  EXPECT_THROW(run("full.h5", 1, true, {}, other), InputError);
  EXPECT_THROW(run("full.h5", 1, false), InputError);  // exists, no --restart
  MPI_Barrier(MPI_COMM_WORLD);
  if (world_rank() == 0) EXPECT_EQ(file_bytes(shared_dir() + "/full.h5"), before);
  EXPECT_THROW(run("", 1, false), InputError);  // --out is the folder itself
  EXPECT_THROW(run("x.h5", 3, false), InputError);  // 3 does not divide 2 ranks
}

TEST(SweepDriver, SlicesMergeToTheSingleRun) {
  ASSERT_EQ(run("s0.h5", 1, false, {}, kTiny, "0/2"), kExitOk);
  ASSERT_EQ(run("s1.h5", 2, false, {}, kTiny, "1/2"), kExitOk);
  if (world_rank() == 0) {
    const auto s0 = sweep::inspect_results(shared_dir() + "/s0.h5");
    EXPECT_EQ(s0.count(sweep::kPending), s0.num_samples - s0.num_samples / 2);
    sweep::merge_results({shared_dir() + "/s0.h5", shared_dir() + "/s1.h5"}, shared_dir() + "/merged.h5");
  }
  expect_same_results(reference(), "merged.h5");
  if (world_rank() == 0)  // the identities come along (each slice recorded those it met)
    EXPECT_EQ(sweep::inspect_results(shared_dir() + "/merged.h5").identity_status, std::vector<std::int8_t>(2, 1));
}
