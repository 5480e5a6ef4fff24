// softdeca train on a tiny synthetic results file written through the sweep's results writer
// (create_results + RowWriter): 4 identities x 6 expressions x 4 materials, V = 48. The
// "FEM" positions are linear(w) plus a smooth nonlinear correction that depends on the
// weights, the identity and the fat stiffness, so the networks have something to learn.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "sweep/results.hpp"
#include "train/config.hpp"
#include "train/dataset.hpp"
#include "train/metrics.hpp"
#include "train/model_file.hpp"
#include "train/pca.hpp"
#include "train/trainer.hpp"

using namespace softdeca;
using softdeca::train::MatXd;
namespace fs = std::filesystem;

namespace {

constexpr int kGrid = 8;                  // kGrid x (kGrid - 2) vertices on a curved sheet
constexpr int kV = kGrid * (kGrid - 2);   // 48

const char* kSpec = R"(name = "train-tiny"
effects = ["elasticity"]
[identities]
template = true
procedural = { count = 3, seed = 7 }
[[expressions]]
kind = "neutral"
[[expressions]]
kind = "random"
count = 5
seed = 11
active = 6
max_weight = 0.9
[materials]
sampling = "sobol"
count = 4
seed = 5
[materials.fat]
model = "neo-hookean"
youngs_kpa = { min = 2.0, max = 10.0, scale = "log" }
poisson = 0.45
)";

/// The synthetic rig of identity i: a curved sheet (x, y, z) with identity-dependent bulges,
/// and 52 random deltas of up to 2 mm.
train::IdentityData synthetic_rig(int i) {
  train::IdentityData id;
  id.neutral.resize(3 * kV);
  for (int a = 0; a < kGrid; ++a)
    for (int b = 0; b < kGrid - 2; ++b) {
      const int v = a * (kGrid - 2) + b;
      const double x = 20.0 * a, y = 25.0 * b;
      id.neutral.segment<3>(3 * v) << x, y, 10.0 * std::sin(0.3 * a) + 3.0 * i * std::cos(0.5 * b) + 2.0 * i;
    }
  std::mt19937 rng(100 + i);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  id.deltas.resize(52, 3 * kV);
  for (Eigen::Index k = 0; k < id.deltas.size(); ++k) id.deltas.data()[k] = u(rng);
  return id;
}

/// The "FEM" correction: quadratic in the weights, scaled by identity and fat stiffness.
Eigen::VectorXd synthetic_correction(int i, const std::array<double, 52>& w, double fat_kpa) {
  Eigen::VectorXd d(3 * kV);
  const double soft = 1.0 / std::sqrt(fat_kpa);
  for (int v = 0; v < kV; ++v) {
    const double phase = 0.4 * v;
    d(3 * v) = soft * (3.0 * w[0] * w[0] * std::sin(phase) + 2.0 * w[1] * w[2]);
    d(3 * v + 1) = soft * (2.5 * w[3] * w[4] * std::cos(phase) + 0.5 * i * w[5]);
    d(3 * v + 2) = soft * (1.5 * (w[6] + w[7]) * (w[6] + w[7]) + 0.3 * i * std::sin(phase) * w[8]);
  }
  return d;
}

std::string tiny_path() { return (fs::temp_directory_path() / ("softdeca_train_tiny_" + std::to_string(::getpid()) + ".h5")).string(); }

/// Writes the tiny results file; `done` = false leaves every row pending, `rigs` = false leaves
/// /identities unwritten (the reader then reconstructs the rigs from /samples/linear).
void write_tiny_results(const std::string& path, bool done, bool rigs = true) {
  const sweep::SweepSpec spec = sweep::parse_spec_text(kSpec, fs::temp_directory_path() / "train-tiny.toml");
  const std::vector<sweep::Sample> samples = sweep::expand_samples(spec);
  sweep::ResultsLayout layout;
  layout.num_vertices = kV;
  layout.faces.resize(2 * (kGrid - 1) * (kGrid - 3), 3);
  int f = 0;
  for (int a = 0; a + 1 < kGrid; ++a)
    for (int b = 0; b + 1 < kGrid - 2; ++b) {
      const int v = a * (kGrid - 2) + b;
      layout.faces.row(f++) << v, v + kGrid - 2, v + 1;
      layout.faces.row(f++) << v + 1, v + kGrid - 2, v + kGrid - 1;
    }
  for (int s = 0; s < 52; ++s) layout.blendshape_names.push_back("shape" + std::to_string(s));
  layout.evaluator = "train-test";
  sweep::create_results(path, spec, samples, layout);
  if (!done) return;
  h5::Handle file = h5::open_file(path, true);
  if (rigs) {
    sweep::IdentityWriter ids(file);
    for (int i = 0; i < 4; ++i) {
      const train::IdentityData d = synthetic_rig(i);
      sweep::IdentityRig rig;
      rig.neutral = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(d.neutral.data(), kV, 3).cast<double>();
      for (int k = 0; k < 52; ++k)
        rig.deltas.push_back(Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(d.deltas.row(k).data(), kV, 3).cast<double>());
      ids.write(i, rig);
    }
  }
  sweep::RowWriter writer(file);
  const auto& cols = sweep::stats_columns();
  std::vector<double> stats(cols.size(), 0.0);
  stats[std::find(cols.begin(), cols.end(), "valid") - cols.begin()] = 1.0;
  stats[std::find(cols.begin(), cols.end(), "converged") - cols.begin()] = 1.0;
  for (const auto& s : samples) {
    const train::IdentityData rig = synthetic_rig(s.identity);
    Eigen::VectorXd lin = rig.neutral.cast<double>();
    for (int k = 0; k < 52; ++k) lin += s.weights[k] * rig.deltas.row(k).transpose().cast<double>();
    const Eigen::VectorXd x = lin + synthetic_correction(s.identity, s.weights, s.params[0]);
    const RowMatX3d L = Eigen::Map<const RowMatX3d>(lin.data(), kV, 3);
    const RowMatX3d X = Eigen::Map<const RowMatX3d>(x.data(), kV, 3);
    writer.write(s.row, X, L, stats, "CONVERGED", sweep::kDone);
  }
}

train::TrainConfig tiny_config(int epochs, unsigned long long seed) {
  train::TrainConfig cfg;
  cfg.net.epochs = epochs;
  cfg.net.patience = epochs;
  cfg.net.seed = seed;
  cfg.net.learning_rate = 3e-3;
  cfg.net.log_every = 100000;
  return cfg;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TrainTiny : ::testing::Test {
  static std::string path;
  static train::Dataset* ds;
  static void SetUpTestSuite() {
    path = tiny_path();
    write_tiny_results(path, true);
    ds = new train::Dataset(train::load_results({path}));
  }
  static void TearDownTestSuite() {
    delete ds;
    fs::remove(path);
  }
  fs::path dir = fs::temp_directory_path() / ("softdeca_train_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  /// Sets `ctx` to the identity and material of `row`; returns the row's 52 weights.
  static std::vector<float> set_row(infer::Context& ctx, long long row) {
    const auto& id = ds->identities[ds->identity[row]];
    ctx.set_identity(id.neutral, id.deltas);
    const Eigen::VectorXd p = ds->materials.row(ds->material[row]).transpose();
    ctx.set_material(std::vector<double>(p.data(), p.data() + p.size()));
    std::vector<float> w(52);
    for (int s = 0; s < 52; ++s) w[s] = static_cast<float>(ds->weights(row, s));
    return w;
  }

  /// max |library correction - trainer correction| (mm) over the test rows of `r`: the library's
  /// add_correction after set_identity / set_material of the row, against basis^T c of the
  /// trainer's predicted coefficients c.
  static double worst_correction_gap(infer::Context& ctx, const train::TrainResult& r) {
    const MatXd c_torch = train::torch_predict_hypernet(r.hypernet, r.test_data.z, r.test_data.w);
    const MatXd basis = r.model.corr_basis.cast<double>();
    double worst = 0;
    for (std::size_t k = 0; k < r.split.test.size(); ++k) {
      const std::vector<float> w = set_row(ctx, r.split.test[k]);
      Eigen::VectorXf corr_lib = Eigen::VectorXf::Zero(3 * kV);
      ctx.add_correction(ctx.correction_coefficients(w.data()), corr_lib.data());
      const Eigen::VectorXd corr_torch = basis.transpose() * c_torch.row(k).transpose();
      worst = std::max(worst, (corr_lib.cast<double>() - corr_torch).cwiseAbs().maxCoeff());
    }
    return worst;
  }
};
std::string TrainTiny::path;
train::Dataset* TrainTiny::ds = nullptr;

}  // namespace

TEST_F(TrainTiny, ReadsTheRowsAndTheRigs) {
  EXPECT_EQ(ds->rows(), 4 * 6 * 4);
  ASSERT_EQ(ds->identities.size(), 4u);
  EXPECT_EQ(ds->materials.rows(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(ds->identities[i].source, "/identities");
    EXPECT_EQ(ds->identities[i].neutral, synthetic_rig(i).neutral);
    EXPECT_EQ(ds->identities[i].deltas, synthetic_rig(i).deltas);
  }
}

TEST(TrainInput, RigsWithoutIdentitiesComeFromTheLinearRows) {
  const std::string path = tiny_path() + ".norigs.h5";
  write_tiny_results(path, true, false);
  const train::Dataset ds = train::load_results({path});
  fs::remove(path);
  ASSERT_EQ(ds.identities.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(ds.identities[i].source, "/identities");
    // The neutral is the zero-weight row's linear skin; the deltas reproduce every linear row.
    EXPECT_LT((ds.identities[i].neutral - synthetic_rig(i).neutral).cwiseAbs().maxCoeff(), 1e-4);
  }
  for (long long r = 0; r < ds.rows(); ++r) {
    const auto& id = ds.identities[ds.identity[r]];
    const Eigen::VectorXd lin = id.neutral.cast<double>() + id.deltas.cast<double>().transpose() * ds.weights.row(r).transpose();
    EXPECT_LT((lin - ds.linear.row(r).transpose().cast<double>()).cwiseAbs().maxCoeff(), 1e-3) << "row " << r;
  }
}

// Test: the last identity and material; validation: the last of the others; train: the rest.
// "random" is the same for one seed; an index equal to the test choice or beyond the data is an error.
TEST_F(TrainTiny, SplitHoldsOutTestAndValidationIdentitiesAndMaterials) {
  const train::Split s = train::make_split(*ds, tiny_config(1, 1));
  EXPECT_EQ(s.test_identity, 3);
  EXPECT_EQ(s.test_material, 3);
  EXPECT_EQ(s.validation_identity, 2);
  EXPECT_EQ(s.validation_material, 2);
  EXPECT_EQ(s.train.size(), 2u * 6 * 2);
  EXPECT_EQ(s.validation.size(), 3u * 6 * 3 - 24u);
  EXPECT_EQ(s.test.size(), 96u - 54u);
  for (long long r : s.train) {
    EXPECT_LT(ds->identity[r], 2);
    EXPECT_LT(ds->material[r], 2);
  }
  for (long long r : s.validation) {
    EXPECT_NE(ds->identity[r], 3);
    EXPECT_NE(ds->material[r], 3);
  }
  for (long long r : s.test) EXPECT_TRUE(ds->identity[r] == 3 || ds->material[r] == 3);

  train::TrainConfig cfg = tiny_config(1, 1);
  cfg.test_identity = cfg.test_material = cfg.validation_identity = cfg.validation_material = "random";
  cfg.split_seed = 9;
  const train::Split a = train::make_split(*ds, cfg), b = train::make_split(*ds, cfg);
  EXPECT_EQ(a.train, b.train);
  EXPECT_EQ(a.test, b.test);
  EXPECT_GE(a.test_identity, 0);
  EXPECT_NE(a.validation_identity, a.test_identity);
  EXPECT_NE(a.validation_material, a.test_material);
  std::set<int> test_ids;
  for (unsigned long long seed = 0; seed < 16; ++seed) {
    cfg.split_seed = seed;
    test_ids.insert(train::make_split(*ds, cfg).test_identity);
  }
  EXPECT_GT(test_ids.size(), 1u);

  cfg = tiny_config(1, 1);
  cfg.validation_identity = "3";
  EXPECT_THROW(train::make_split(*ds, cfg), InputError);  // the test identity
  cfg.validation_identity = "7";
  EXPECT_THROW(train::make_split(*ds, cfg), InputError);
}

// summary.json's split gives back the same rows (what softdeca eval selects by default: test).
TEST_F(TrainTiny, SummarySplitGivesBackTheRows) {
  const train::TrainResult r = train::train_model(*ds, tiny_config(2, 1), "test");
  EXPECT_EQ(train::split_rows(*ds, r.summary, "test", "summary.json"), r.split.test);
  EXPECT_EQ(train::split_rows(*ds, r.summary, "validation", "summary.json"), r.split.validation);
  EXPECT_EQ(train::split_rows(*ds, r.summary, "train", "summary.json"), r.split.train);
  for (const char* part : {"validation", "test"})
    for (const char* net : {"hypernet", "baseline", "linear", "pca_projection"})
      EXPECT_GT(r.summary["errors_mm"][part][net]["mean_mm"].get<double>(), 0.0) << part << " " << net;
  EXPECT_EQ(r.summary["split"]["test_rows"].get<std::size_t>(), r.split.test.size());
  Json legacy = r.summary;  // a model of before the test split: holdout_* were its validation rows
  legacy["split"] = {{"holdout_identities", r.summary["split"]["validation_identities"]},
                     {"holdout_materials", r.summary["split"]["validation_materials"]}};
  EXPECT_THROW(train::split_rows(*ds, legacy, "test", "summary.json"), InputError);
  EXPECT_FALSE(train::split_rows(*ds, legacy, "validation", "summary.json").empty());
}

TEST_F(TrainTiny, TrainingLossFalls) {
  const train::TrainResult r = train::train_model(*ds, tiny_config(300, 1), "test");
  for (const auto* net : {&r.hypernet, &r.baseline}) {
    ASSERT_EQ(net->curve.size(), 300u);
    EXPECT_LT(net->curve.back().train_rms_mm, 0.3 * net->curve.front().train_rms_mm);
  }
  EXPECT_GE(r.model.k(), 1u);
  EXPECT_LT(r.summary["errors_mm"]["train"]["hypernet"]["mean_mm"].get<double>(),
            r.summary["errors_mm"]["train"]["linear"]["mean_mm"].get<double>());
}

// The support: vertices by descending centred energy until the share is reached; exactly zero
// columns elsewhere (so the PCA basis is exactly zero there); the mean untouched.
TEST(TrainSupport, KeepsTheFewestVerticesReachingTheEnergyShare) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  const int rows = 20, V = 10;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(rows, 3 * V);
  // Vertex v varies with standard deviation 10^-v: vertices 0, 1 carry all but ~1e-4 of the energy.
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 3 * V; ++c) X(r, c) = 7.0 + std::pow(10.0, -(c / 3)) * n01(rng);
  const Eigen::VectorXd mean = X.colwise().mean().transpose();
  auto Y = X;
  const train::CorrectionSupport s = train::restrict_to_support(Y, 0.999);
  EXPECT_EQ(s.vertices, 2);
  EXPECT_GT(s.energy_dropped, 0.0);
  EXPECT_LT(s.energy_dropped, 1e-3);
  EXPECT_TRUE(s.mean.isApprox(mean, 1e-14));
  EXPECT_TRUE((Y.rightCols(3 * (V - 2)).array() == 0.0).all());
  EXPECT_NEAR(Y.leftCols(6).colwise().sum().cwiseAbs().maxCoeff(), 0.0, 1e-12);  // centred
  const train::Pca p = train::pca_gram(Y, 4, 1.0);
  EXPECT_TRUE((p.basis.rightCols(3 * (V - 2)).array() == 0.0).all());

  auto Z = X;
  const train::CorrectionSupport all = train::restrict_to_support(Z, 1.0);
  EXPECT_EQ(all.vertices, V);
  EXPECT_EQ(all.energy_dropped, 0.0);
}

// The trained model's basis is zero exactly off the support that summary.json reports.
TEST_F(TrainTiny, CorrectionBasisLivesOnTheReportedSupport) {
  train::TrainConfig cfg = tiny_config(5, 1);
  cfg.correction_support = 0.99;
  const train::TrainResult r = train::train_model(*ds, cfg, "test");
  const auto& B = r.model.corr_basis;  // K by 3V
  long used = 0;
  for (Eigen::Index v = 0; v < B.cols() / 3; ++v) used += B.middleCols(3 * v, 3).cwiseAbs().maxCoeff() > 0 ? 1 : 0;
  const long reported = r.summary["sizes"]["correction_support_vertices"].get<long>();
  EXPECT_EQ(used, reported);
  EXPECT_LT(reported, kV);
  EXPECT_LE(r.summary["sizes"]["correction_energy_outside_support"].get<double>(), 0.01 + 1e-12);
}

// Row drop: the (vector, vertex) rows of smallest lambda_k |b_kv|^2 go, within the share; a
// share of 0 keeps every row.
TEST(TrainRowDrop, DropsTheRowsOfSmallestVarianceWithinTheShare) {
  train::Pca p;
  const int V = 4;
  p.basis.setZero(2, 3 * V);
  // direction 0 (variance 1): vertex rows with |b|^2 = 0.7, 0.2, 0.09, 0.01;
  // direction 1 (variance 0.01): 0.25 each.  e = 0.7 0.2 0.09 0.01 | 0.0025 x 4; sum 1.01
  const double b0[V] = {0.7, 0.2, 0.09, 0.01};
  for (int v = 0; v < V; ++v) {
    p.basis(0, 3 * v) = std::sqrt(b0[v]);
    p.basis(1, 3 * v + 1) = 0.5;
  }
  p.variances = Eigen::Vector2d(1.0, 0.01);
  train::Pca none = p;
  const train::RowDrop kept = train::drop_small_rows(none, 0.0);
  EXPECT_EQ(kept.rows_kept, 8);
  EXPECT_EQ(kept.energy_dropped, 0.0);
  // 0.02 of 1.01 = 0.0202: the four rows of direction 1 (0.01) and vertex 3 of direction 0 (0.01)
  const train::RowDrop r = train::drop_small_rows(p, 0.02);
  EXPECT_EQ(r.rows_kept, 3);
  EXPECT_EQ(r.rows_total, 8);
  EXPECT_NEAR(r.energy_dropped, 0.02 / 1.01, 1e-12);
  EXPECT_TRUE((p.basis.row(1).array() == 0.0).all());
  EXPECT_EQ(p.basis(0, 9), 0.0);
  EXPECT_EQ(p.basis(0, 6), std::sqrt(0.09));
}

// With rows dropped the basis is not orthogonal: the targets are least-squares coefficients,
// the library picks its sparse kernel by the bytes it reads and still equals the trainer.
TEST_F(TrainTiny, SparseBasisLibraryEqualsTorchPrediction) {
  train::TrainConfig cfg = tiny_config(30, 2);
  cfg.correction_row_drop = 0.02;
  const train::TrainResult r = train::train_model(*ds, cfg, "test");
  const double density = r.summary["sizes"]["correction_basis_density"].get<double>();
  EXPECT_LT(density, 1.0);
  EXPECT_LE(r.summary["sizes"]["correction_row_energy_dropped"].get<double>(), 0.02);
  const auto& B = r.model.corr_basis;
  long long nonzero_rows = 0;
  for (Eigen::Index k = 0; k < B.rows(); ++k)
    for (Eigen::Index v = 0; v < B.cols() / 3; ++v) nonzero_rows += B.block(k, 3 * v, 1, 3).cwiseAbs().maxCoeff() > 0;
  EXPECT_NEAR(double(nonzero_rows) / double(B.size() / 3), density, 1e-12);
  // least squares: the residual of the targets is orthogonal to every basis vector
  const auto& row0 = r.split.train[0];
  const Eigen::VectorXd d = (ds->positions.row(row0).cast<double>() - ds->linear.row(row0).cast<double>()).transpose() -
                            r.model.corr_mean.cast<double>();
  const Eigen::VectorXd residual = d - B.cast<double>().transpose() * r.train_data.c.row(0).transpose();
  EXPECT_LT((B.cast<double>() * residual).cwiseAbs().maxCoeff(), 1e-9 * (B.cast<double>() * d).cwiseAbs().maxCoeff() + 1e-12);

  const std::string file = (dir / "sparse.sdm").string();
  train::write_sdm(file, r.model);
  for (auto kernel : {infer::CorrectionKernel::sparse, infer::CorrectionKernel::support}) {
    infer::Context ctx(infer::Model::load(file, kernel));
    EXPECT_LT(worst_correction_gap(ctx, r), 1e-5) << "kernel " << int(kernel);
  }
}

// The basis is stored as bfloat16 by default (rounded before the targets are computed), as int16
// (per-vector grid) or float32 on request; the library picks the matching kernel and equals the trainer
// in each case; summary.json reports what the storage costs against the float basis.
TEST_F(TrainTiny, BasisEncodingInt16Bfloat16OrFloat32) {
  for (const char* encoding : {"int16", "bfloat16", "float32"}) {
    train::TrainConfig cfg = tiny_config(20, 1);
    cfg.basis_encoding = encoding;
    const train::TrainResult r = train::train_model(*ds, cfg, "test");
    const bool i16 = std::string(encoding) == "int16", bf16 = std::string(encoding) == "bfloat16";
    EXPECT_EQ(r.model.corr_scale.size(), i16 ? Eigen::Index(r.model.k()) : 0);
    EXPECT_EQ(r.model.corr_bfloat16, bf16);
    EXPECT_EQ(r.summary["sizes"]["correction_basis_encoding"].get<std::string>(), encoding);
    const double change = r.summary["sizes"]["correction_quantization_max_change_mm"].get<double>();
    const auto& qerr = r.summary["sizes"]["correction_quantization_error_mm"];
    if (i16) {
      EXPECT_GT(change, 0.0);
      EXPECT_LE(change, 0.51 * r.model.corr_scale.maxCoeff());
    } else if (bf16) {
      EXPECT_GT(change, 0.0);
      EXPECT_LE(change, std::ldexp(double(r.model.corr_basis.cwiseAbs().maxCoeff()), -8));
    } else {
      EXPECT_EQ(change, 0.0);
    }
    for (const char* part : {"train", "test"}) {
      const double mean = qerr[part]["mean_mm"].get<double>(), max = qerr[part]["max_mm"].get<double>();
      if (change == 0.0) EXPECT_EQ(max, 0.0) << encoding << " " << part;
      else EXPECT_GT(max, 0.0) << encoding << " " << part;
      EXPECT_LE(mean, max);
    }
    const std::string file = (dir / (std::string(encoding) + ".sdm")).string();
    train::write_sdm(file, r.model);
    if (!i16) EXPECT_THROW(infer::Model::load(file, infer::CorrectionKernel::support_i16), infer::Error);
    if (!i16) EXPECT_THROW(infer::Model::load(file, infer::CorrectionKernel::fused_i16), infer::Error);
    if (!bf16) EXPECT_THROW(infer::Model::load(file, infer::CorrectionKernel::fused_bf16), infer::Error);
    EXPECT_TRUE(train::read_sdm(file).corr_basis == r.model.corr_basis);
    EXPECT_EQ(train::read_sdm(file).corr_bfloat16, bf16);
    const std::vector<infer::CorrectionKernel> kernels =
        i16    ? std::vector{infer::CorrectionKernel::support_i16, infer::CorrectionKernel::fused_i16}
        : bf16 ? std::vector{infer::CorrectionKernel::fused_bf16, infer::CorrectionKernel::support}
               : std::vector{infer::CorrectionKernel::automatic};
    if (bf16) EXPECT_EQ(infer::Model::load(file)->correction_kernel(), infer::CorrectionKernel::fused_bf16);
    for (const auto kernel : kernels) {
      infer::Context ctx(infer::Model::load(file, kernel));
      EXPECT_LT(worst_correction_gap(ctx, r), 1e-5) << encoding << " kernel " << int(kernel);
    }
  }
}

TEST_F(TrainTiny, SameSeedSameModelFileBitwise) {
  const std::string a = (dir / "a.sdm").string(), b = (dir / "b.sdm").string(), c = (dir / "c.sdm").string();
  train::write_sdm(a, train::train_model(*ds, tiny_config(40, 3), "test").model);
  train::write_sdm(b, train::train_model(*ds, tiny_config(40, 3), "test").model);
  train::write_sdm(c, train::train_model(*ds, tiny_config(40, 4), "test").model);
  EXPECT_EQ(file_bytes(a), file_bytes(b));
  EXPECT_NE(file_bytes(a), file_bytes(c));
}

// Descriptor noise and weight decay draw from the seeded generator and change the model: still
// bitwise reproducible for one seed, and different from training without them.
TEST_F(TrainTiny, RegularisedTrainingIsReproducible) {
  const std::string a = (dir / "ra.sdm").string(), b = (dir / "rb.sdm").string(), c = (dir / "rc.sdm").string();
  train::TrainConfig cfg = tiny_config(8, 3);
  cfg.net.descriptor_noise = 0.0;
  train::write_sdm(c, train::train_model(*ds, cfg, "test").model);
  cfg.net.descriptor_noise = 0.3;
  cfg.net.weight_decay = 1e-4;
  const train::TrainResult r = train::train_model(*ds, cfg, "test");
  train::write_sdm(a, r.model);
  train::write_sdm(b, train::train_model(*ds, cfg, "test").model);
  EXPECT_EQ(file_bytes(a), file_bytes(b));
  EXPECT_NE(file_bytes(a), file_bytes(c));
  EXPECT_EQ(r.summary["training"]["descriptor_noise"].get<double>(), 0.3);
  EXPECT_LT(r.hypernet.curve.back().train_rms_mm, r.hypernet.curve.front().train_rms_mm);
}

// The model file evaluated by the inference library (softdeca::infer::Context) equals the
// trainer's libtorch prediction x = linear + corr_mean + U c for the same rows: the correction
// to 1e-5 mm; the whole positions (the library sums the rig in float32 at coordinates of up to
// 140 mm, float32 spacing 1.5e-5 mm there) to 1e-4 mm.
TEST_F(TrainTiny, LibraryOutputEqualsTorchPrediction) {
  train::TrainConfig cfg = tiny_config(100, 2);
  cfg.basis_encoding = "int16";  // this test's kernels are the int16 ones (bfloat16: BasisEncoding...)
  const train::TrainResult r = train::train_model(*ds, cfg, "test");
  const std::string file = (dir / "model.sdm").string();
  train::write_sdm(file, r.model);
  const auto& rows = r.split.test;
  const MatXd c_torch = train::torch_predict_hypernet(r.hypernet, r.test_data.z, r.test_data.w);
  const Eigen::MatrixXd U = r.model.corr_basis.cast<double>().transpose();
  const int n3 = 3 * kV;
  double worst_correction = 0, worst_positions = 0;
  // the automatic kernel and the fused rig + int16 pass (fused_i16)
  ASSERT_GT(r.model.corr_scale.size(), 0);
  const auto model = train::load_model(file);
  infer::Context automatic(model), fused(infer::Model::load(file, infer::CorrectionKernel::fused_i16));
  for (infer::Context* ctx_ptr : {&automatic, &fused})
  for (std::size_t k = 0; k < rows.size(); ++k) {
    infer::Context& ctx = *ctx_ptr;
    const long long row = rows[k];
    const auto& id = ds->identities[ds->identity[row]];
    const std::vector<float> w = set_row(ctx, row);
    // Trainer: the rig in double, the correction from libtorch's coefficients.
    const Eigen::VectorXd corr_torch = r.model.corr_mean.cast<double>() + U * c_torch.row(k).transpose();
    Eigen::VectorXd rig = id.neutral.cast<double>();
    for (int s = 0; s < 52; ++s) rig += double(w[s]) * id.deltas.row(s).transpose().cast<double>();
    // Library: the correction alone (U c + mean), then the whole evaluation.
    const float* c = ctx.correction_coefficients(w.data());
    Eigen::VectorXf corr_lib = r.model.corr_mean;
    ctx.add_correction(c, corr_lib.data());
    worst_correction = std::max(worst_correction, (corr_lib.cast<double>() - corr_torch).cwiseAbs().maxCoeff());
    const Eigen::Map<const Eigen::VectorXf> x(ctx.evaluate(w), n3);
    worst_positions = std::max(worst_positions, (x.cast<double>() - (rig + corr_torch)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_correction, 1e-5) << "max |correction_library - correction_torch| = " << worst_correction << " mm";
  EXPECT_LT(worst_positions, 1e-4) << "max |x_library - x_torch| = " << worst_positions << " mm";
  std::printf("library vs torch: correction %.3g mm, positions %.3g mm\n", worst_correction, worst_positions);
  // The evaluation writes its figures, meshes and CSV.
  const Json e = train::evaluate_rows(model, *ds, rows, dir);
  EXPECT_EQ(e["rows"].get<long long>(), static_cast<long long>(rows.size()));
  EXPECT_LT(e["model"]["mean_mm"].get<double>(), e["linear"]["mean_mm"].get<double>());
  EXPECT_TRUE(fs::exists(dir / "errors_model.ply"));
  EXPECT_TRUE(fs::exists(dir / "regions.csv"));
}

// The tiny file for the CLI tests train_cli_* (fixture train_tiny; tests/train/cli.cmake), and
// one whose rows are all pending (no usable row: exit 2).
TEST(TrainInput, WritesTheCliFiles) {
  const fs::path dir = fs::path(SOFTDECA_BINARY_DIR) / "tests" / "train";
  fs::create_directories(dir);
  write_tiny_results((dir / "tiny.h5").string(), true);
  write_tiny_results((dir / "tiny_pending.h5").string(), false);
  EXPECT_EQ(train::load_results({(dir / "tiny.h5").string()}).rows(), 96);
}

TEST(TrainInput, NoUsableRowIsAnInputError) {
  const std::string path = tiny_path() + ".pending.h5";
  write_tiny_results(path, false);
  EXPECT_THROW(train::load_results({path}), InputError);
  fs::remove(path);
  EXPECT_THROW(train::load_results({path}), InputError);
}

// Rows of different FEM code (or templates) are never trained together: /meta/physics_version.
TEST(TrainInput, FilesOfDifferentPhysicsAreAnInputError) {
  const std::string a = tiny_path() + ".a.h5", b = tiny_path() + ".b.h5";
  write_tiny_results(a, true);
  write_tiny_results(b, true);
  EXPECT_EQ(train::load_results({a, b}).rows(), 192);
  {
    h5::Handle file = h5::open_file(b, true);
    h5::Handle meta(H5Gopen2(file, "meta", H5P_DEFAULT));
    h5::write_attr(meta, "physics_version", 7LL);
  }
  try {
    train::load_results({a, b});
    ADD_FAILURE() << "files of physics versions 0 and 7 trained together";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/meta/physics_version: is 7"), std::string::npos) << e.what();
  }
  fs::remove(a);
  fs::remove(b);
}

// Rows computed with other result-changing PETSc options (/meta/physics_options) neither.
TEST(TrainInput, FilesOfDifferentPhysicsOptionsAreAnInputError) {
  const std::string a = tiny_path() + ".oa.h5", b = tiny_path() + ".ob.h5";
  write_tiny_results(a, true);
  write_tiny_results(b, true);
  {
    h5::Handle file = h5::open_file(b, true);
    h5::Handle meta(H5Gopen2(file, "meta", H5P_DEFAULT));
    h5::write_attr(meta, "physics_options", std::string("-softdeca_target_inside_skin 1"));
  }
  try {
    train::load_results({a, b});
    ADD_FAILURE() << "files of two physics options trained together";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/meta/physics_options: is '-softdeca_target_inside_skin 1'"),
              std::string::npos)
        << e.what();
  }
  fs::remove(a);
  fs::remove(b);
}

// The sweeps' fixed per-vertex material maps (/meta/local_material_maps) come with the data set;
// files with other maps (or none beside some) are an InputError naming the field, since the rows'
// parameters do not say which map they ran with.
TEST(TrainInput, PerVertexMaterialMapsAreReadAndMustAgree) {
  const std::string a = tiny_path() + ".ma.h5", b = tiny_path() + ".mb.h5";
  write_tiny_results(a, true);
  write_tiny_results(b, true);
  const auto add_map = [](const std::string& path, double scale) {
    h5::Handle file = h5::open_file(path, true);
    h5::Handle g = h5::ensure_group(file, "meta/local_material_maps");
    std::vector<double> youngs(kV);
    for (int v = 0; v < kV; ++v) youngs[v] = scale * (1.0 + 0.01 * v);
    h5::write_matrix(g, "youngs_factor", youngs.data(), youngs.size(), 0);
    h5::write_attr(g, "file", std::string("cheeks.csv"));
  };
  EXPECT_TRUE(train::load_results({a}).youngs_map.empty());
  add_map(b, 1.0);
  const train::Dataset one = train::load_results({b});
  ASSERT_EQ(one.youngs_map.size(), static_cast<std::size_t>(kV));
  EXPECT_DOUBLE_EQ(one.youngs_map[3], 1.03);
  EXPECT_TRUE(one.strength_map.empty());
  EXPECT_EQ(one.map_file, "cheeks.csv");
  const auto refused = [](const std::vector<std::string>& files) {
    try {
      train::load_results(files);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused({a, b}).find("/meta/local_material_maps: per-vertex material maps (cheeks.csv) differ"),
            std::string::npos) << refused({a, b});
  add_map(a, 2.0);  // the same file name, other values
  EXPECT_NE(refused({a, b}).find("/meta/local_material_maps"), std::string::npos) << refused({a, b});
  fs::remove(a);
  fs::remove(b);
}

TEST(TrainInput, ConfigKeysAreChecked) {
  const fs::path p = fs::temp_directory_path() / ("softdeca_train_cfg_" + std::to_string(::getpid()) + ".toml");
  auto with = [&](const std::string& text) {
    std::ofstream(p) << text;
    return p.string();
  };
  EXPECT_EQ(train::read_train_config(with("[train]\nepochs = 7\n[split]\ntest_material = \"none\"\nvalidation_identity = \"random\"\n")).net.epochs, 7);
  EXPECT_THROW(train::read_train_config(with("[train]\nepoch = 7\n")), InputError);
  EXPECT_THROW(train::read_train_config(with("[train]\nepochs = 0\n")), InputError);
  EXPECT_THROW(train::read_train_config(with("[pca]\ncorrection_variance = 1.5\n")), InputError);
  EXPECT_THROW(train::read_train_config(with("[hypernet]\nactivation = \"gelu\"\n")), InputError);
  EXPECT_THROW(train::read_train_config(with("[split]\ntest_identity = \"first\"\n")), InputError);
  fs::remove(p);
}
