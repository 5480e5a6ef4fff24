// Results file: creation, inspection, row writes, status ordering, merge, damaged files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "results_fixture.hpp"
#include "sweep/results.hpp"

using namespace softdeca;
using namespace softdeca::sweep;
namespace fs = std::filesystem;

namespace {
const fs::path kTiny = sweep::testing::kTinySpec;

struct Fixture : sweep::testing::TinyResults {
  RowMatX3d row_value(int row) const {
    RowMatX3d m(4, 3);
    for (int k = 0; k < 12; ++k) m.data()[k] = row + 0.25 * k;
    return m;
  }
  void write_rows(const std::string& file, int first, int last, int step = 1) {
    h5::Handle f = h5::open_file(file, true);
    RowWriter w(f);
    for (int r = first; r < last; r += step) {
      const bool ok = r % 7 != 3;
      w.write(r, ok ? row_value(r) : RowMatX3d(), ok ? row_value(-r) : RowMatX3d(),
              std::vector<double>(stats_columns().size(), r), ok ? "CONVERGED" : "DIVERGED", ok ? kDone : kFailed);
    }
  }
  std::vector<float> positions(const std::string& file) {
    h5::Handle f = h5::open_file(file, false);
    h5::Handle ds(H5Dopen2(f, "samples/positions", H5P_DEFAULT));
    std::vector<float> v(samples.size() * 12);
    EXPECT_GE(H5Dread(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    return v;
  }
};
}  // namespace

TEST_F(Fixture, CreateThenInspect) {
  create_results(path("a.h5"), spec, samples, layout);
  const ResultsInfo info = inspect_results(path("a.h5"));
  EXPECT_EQ(info.spec_hash, spec.hash);
  EXPECT_EQ(info.num_samples, static_cast<long long>(samples.size()));
  EXPECT_EQ(info.num_vertices, 4);
  EXPECT_EQ(info.count(kPending), info.num_samples);
  h5::Handle f = h5::open_file(path("a.h5"), false);
  const auto params = h5::read_matrix_d(f, "samples/params", path("a.h5"));
  ASSERT_EQ(params.rows(), info.num_samples);
  EXPECT_EQ(params(5, 6), samples[5].params[6]);
  const auto w = h5::read_matrix_d(f, "samples/weights", path("a.h5"));
  EXPECT_EQ(w.cols(), 52);
  EXPECT_EQ(h5::read_strings(f, "meta/param_names", "")[0], "fat.youngs_kpa");
  EXPECT_EQ(h5::read_strings(f, "meta/spec_text", "")[0], spec.text);
  // Positions are chunked one sample per chunk.
  h5::Handle ds(H5Dopen2(f, "samples/positions", H5P_DEFAULT));
  h5::Handle dcpl(H5Dget_create_plist(ds));
  hsize_t chunk[3] = {0, 0, 0};
  ASSERT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
  EXPECT_EQ(chunk[0], 1u);
  EXPECT_EQ(chunk[1], 4u);
}

// A spec's fixed per-vertex material maps are stored once under /meta (every row uses them);
// a spec without maps writes no such group.
TEST_F(Fixture, PerVertexMaterialMapsAreStoredWithTheRows) {
  create_results(path("plain.h5"), spec, samples, layout);
  EXPECT_FALSE(h5::exists(h5::open_file(path("plain.h5"), false), "meta/local_material_maps"));
  SweepSpec mapped = spec;
  auto maps = std::make_shared<fem::LocalMaterialSettings::VertexMaps>();
  maps->youngs = {1.0, 2.0, 0.5, 4.0};
  mapped.effect_settings.local_materials.maps = maps;
  mapped.effect_settings.local_materials.map_file = "/some/where/cheeks.csv";
  create_results(path("mapped.h5"), mapped, samples, layout);
  h5::Handle f = h5::open_file(path("mapped.h5"), false);
  const auto youngs = h5::read_matrix_d(f, "meta/local_material_maps/youngs_factor", path("mapped.h5"));
  ASSERT_EQ(youngs.rows(), 4);
  EXPECT_EQ(youngs(1, 0), 2.0);
  EXPECT_EQ(youngs(2, 0), 0.5);
  EXPECT_FALSE(h5::exists(f, "meta/local_material_maps/strength_factor"));
  h5::Handle g(H5Gopen2(f, "meta/local_material_maps", H5P_DEFAULT));
  EXPECT_EQ(h5::read_attr_string(g, "file", path("mapped.h5")), "cheeks.csv");
}

TEST_F(Fixture, RowsAndStatus) {
  create_results(path("a.h5"), spec, samples, layout);
  write_rows(path("a.h5"), 0, 10);
  const ResultsInfo info = inspect_results(path("a.h5"));
  EXPECT_EQ(info.status[0], kDone);
  EXPECT_EQ(info.status[3], kFailed);
  EXPECT_EQ(info.status[10], kPending);
  const auto p = positions(path("a.h5"));
  EXPECT_FLOAT_EQ(p[2 * 12 + 5], 2 + 0.25f * 5);
  EXPECT_TRUE(std::isnan(p[3 * 12]));  // failed rows hold NaN
}

TEST_F(Fixture, MergeOfSlicesEqualsOneFile) {
  const int N = static_cast<int>(samples.size());
  create_results(path("full.h5"), spec, samples, layout);
  write_rows(path("full.h5"), 0, N);
  create_results(path("s0.h5"), spec, samples, layout);
  write_rows(path("s0.h5"), 0, N / 2);
  create_results(path("s1.h5"), spec, samples, layout);
  write_rows(path("s1.h5"), N / 2, N);
  const ResultsInfo m = merge_results({path("s0.h5"), path("s1.h5")}, path("merged.h5"));
  EXPECT_EQ(m.count(kPending), 0);
  EXPECT_EQ(inspect_results(path("merged.h5")).status, inspect_results(path("full.h5")).status);
  const auto a = positions(path("merged.h5")), b = positions(path("full.h5"));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
  EXPECT_THROW(merge_results({path("s0.h5")}, path("merged.h5")), InputError);  // never overwrites
}

TEST_F(Fixture, MergeRefusesOtherSpecs) {
  create_results(path("a.h5"), spec, samples, layout);
  SweepSpec other = spec;
  other.hash = "0000000000000000";
  create_results(path("b.h5"), other, samples, layout);
  EXPECT_THROW(merge_results({path("a.h5"), path("b.h5")}, path("m.h5")), InputError);
  EXPECT_FALSE(fs::exists(path("m.h5")));
}

TEST_F(Fixture, DamagedFilesAreInputErrorsAndLeftAlone) {
  create_results(path("a.h5"), spec, samples, layout);
  write_rows(path("a.h5"), 0, 5);
  const auto size = fs::file_size(path("a.h5"));
  fs::copy_file(path("a.h5"), path("t.h5"));
  fs::resize_file(path("t.h5"), size / 2);
  EXPECT_THROW(inspect_results(path("t.h5")), InputError);
  EXPECT_EQ(fs::file_size(path("t.h5")), size / 2);
  std::ofstream(path("junk.h5")) << "not an hdf5 file at all";
  EXPECT_THROW(inspect_results(path("junk.h5")), InputError);
  EXPECT_THROW(inspect_results(dir.string()), InputError);
  EXPECT_THROW(inspect_results(path("missing.h5")), InputError);
  // Garbage over the start of the file (superblock).
  fs::copy_file(path("a.h5"), path("c.h5"));
  {
    std::fstream c(path("c.h5"), std::ios::in | std::ios::out | std::ios::binary);
    const std::string junk(64, 'x');
    c.write(junk.data(), junk.size());
  }
  EXPECT_THROW(inspect_results(path("c.h5")), InputError);
}

TEST_F(Fixture, XdmfNamesEverySample) {
  write_xdmf(path("a.xmf"), "a.h5", 3, 4, 4);
  std::ifstream in(path("a.xmf"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(text.find("sample_2"), std::string::npos);
  EXPECT_NE(text.find("a.h5:/samples/positions"), std::string::npos);
  EXPECT_NE(text.find("a.h5:/meta/skin_faces"), std::string::npos);
}
