// merge_results on bad input: no output and no `*.merging.*` temporary left, whichever check
// fails (before or after the temporary file exists). Also writes two conflicting results files
// for the 2-rank CLI test sweep_merge_conflict_mpi (fixture sweep_merge_conflict).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "results_fixture.hpp"
#include "sweep/results.hpp"

using namespace softdeca;
using namespace softdeca::sweep;
namespace fs = std::filesystem;

namespace {

const fs::path kTiny = sweep::testing::kTinySpec;

struct MergeErrors : sweep::testing::TinyResults {

  /// A results file with rows 0..rows-1 done, positions offset by `offset`.
  void write_done_rows(const std::string& file, int rows, double offset) {
    create_results(file, spec, samples, layout);
    h5::Handle f = h5::open_file(file, true);
    RowWriter w(f);
    for (int r = 0; r < rows; ++r) {
      RowMatX3d m(4, 3);
      for (int k = 0; k < 12; ++k) m.data()[k] = r + 0.25 * k + offset;
      w.write(r, m, m, std::vector<double>(stats_columns().size(), r), "CONVERGED", kDone);
    }
  }
  /// Names in `folder` containing ".merging.".
  static std::vector<std::string> temporaries(const fs::path& folder) {
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(folder))
      if (e.path().filename().string().find(".merging.") != std::string::npos) left.push_back(e.path().string());
    return left;
  }
};

}  // namespace

// Row 1 done in both inputs with different positions: found while copying rows, i.e. after the
// temporary file was created.
TEST_F(MergeErrors, ConflictingRowsLeaveNoTemporaryAndNoOutput) {
  write_done_rows(path("a.h5"), 3, 0.0);
  write_done_rows(path("b.h5"), 3, 0.5);
  try {
    merge_results({path("a.h5"), path("b.h5")}, path("m.h5"));
    ADD_FAILURE() << "merge accepted conflicting rows";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/samples/positions") << e.what();
  }
  EXPECT_FALSE(fs::exists(path("m.h5")));
  EXPECT_EQ(temporaries(dir), std::vector<std::string>{});
}

// An unreadable second input (truncated HDF5) is found before the temporary file exists.
TEST_F(MergeErrors, DamagedInputLeavesNothing) {
  write_done_rows(path("a.h5"), 3, 0.0);
  std::ofstream(path("junk.h5")) << "not an hdf5 file";
  EXPECT_THROW(merge_results({path("a.h5"), path("junk.h5")}, path("m.h5")), InputError);
  EXPECT_FALSE(fs::exists(path("m.h5")));
  EXPECT_EQ(temporaries(dir), std::vector<std::string>{});
}

// The two conflicting inputs for the CLI test (kept in the build folder).
TEST_F(MergeErrors, WritesConflictingInputsForCli) {
  const fs::path cli = fs::path(SOFTDECA_BINARY_DIR) / "tests" / "sweep" / "merge_errors";
  fs::create_directories(cli);
  for (const char* name : {"conflict_a.h5", "conflict_b.h5", "conflict_merged.h5"}) fs::remove(cli / name);
  write_done_rows((cli / "conflict_a.h5").string(), 3, 0.0);
  write_done_rows((cli / "conflict_b.h5").string(), 3, 0.5);
  EXPECT_TRUE(fs::exists(cli / "conflict_b.h5"));
}
