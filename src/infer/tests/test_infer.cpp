// Tests of the inference library: file round trip, validation errors, evaluation against a
// double-precision reference, C vs C++ API, threads, identity files, name lookups.
#include <gtest/gtest.h>

#include "../src/i16_tiles.hpp"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <thread>

#include <unistd.h>

#include "softdeca/infer/c_api.h"
#include "softdeca/infer/rig.hpp"
#include "synthetic_model.hpp"

namespace fs = std::filesystem;
using namespace softdeca::infer;
using softdeca::infer::testing::Random;
using softdeca::infer::testing::SyntheticSpec;
using softdeca::infer::testing::synthetic_model;

namespace {

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("softdeca_infer_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void write_bytes(const fs::path& p, const std::string& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(b.data(), std::streamsize(b.size()));
}

std::uint64_t get_u64(const std::string& b, std::size_t at) {
  std::uint64_t x = 0;
  for (int k = 0; k < 8; ++k) x |= std::uint64_t(static_cast<unsigned char>(b[at + k])) << (8 * k);
  return x;
}
void put_u32(std::string& b, std::size_t at, std::uint32_t x) {
  for (int k = 0; k < 4; ++k) b[at + k] = char((x >> (8 * k)) & 0xFF);
}
void put_u64(std::string& b, std::size_t at, std::uint64_t x) {
  for (int k = 0; k < 8; ++k) b[at + k] = char((x >> (8 * k)) & 0xFF);
}

/// Offset of a section's 16-byte header (tag, payload_bytes) in a model file's bytes.
std::size_t section_at(const std::string& b, const std::string& tag) {
  std::string padded = tag;
  padded.resize(8, ' ');
  std::size_t at = 16;
  while (at + 16 <= b.size()) {
    if (b.compare(at, 8, padded) == 0) return at;
    at += 16 + get_u64(b, at + 8);
  }
  ADD_FAILURE() << "no section " << tag;
  return 0;
}

// ---- reference: the format's formulas, in double, with plain loops ----
double act(Activation a, double x) {
  switch (a) {
    case Activation::relu: return x > 0 ? x : 0;
    case Activation::tanh: return std::tanh(x);
    case Activation::silu: return x / (1 + std::exp(-x));
    default: return x;
  }
}

std::vector<double> reference_positions(const ModelFile& m, const Eigen::VectorXf& N0, const MatrixXfR& D,
                                        const std::vector<double>& material, const std::vector<float>& w) {
  const std::size_t n3 = 3ull * m.num_vertices;
  std::vector<double> z;
  for (std::uint32_t k = 0; k < m.d_id(); ++k) {
    double dot = 0;
    for (std::size_t i = 0; i < n3; ++i) dot += (double(N0[i]) - m.idpca_mean[i]) * m.idpca_basis(k, i);
    z.push_back(dot / m.idpca_scale[k]);
  }
  for (std::uint32_t j = 0; j < m.d_mat(); ++j) z.push_back((material[j] - m.matnorm_offset[j]) / m.matnorm_scale[j]);
  std::vector<double> h = z;
  for (const auto& l : m.hyper) {
    std::vector<double> y(std::size_t(l.W.rows()));
    for (Eigen::Index o = 0; o < l.W.rows(); ++o) {
      double s = l.b[o];
      for (Eigen::Index i = 0; i < l.W.cols(); ++i) s += double(l.W(o, i)) * h[std::size_t(i)];
      y[std::size_t(o)] = act(l.activation, s);
    }
    h = y;
  }
  std::vector<double> theta(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) theta[i] = float(h[i]);  // the library stores theta as f32
  std::vector<double> x(w.begin(), w.end());
  std::size_t at = 0;
  for (const auto& l : m.main) {
    std::vector<double> y(l.out);
    for (std::uint32_t o = 0; o < l.out; ++o) {
      double s = theta[at + std::size_t(l.out) * l.in + o];
      for (std::uint32_t i = 0; i < l.in; ++i) s += theta[at + std::size_t(o) * l.in + i] * x[i];
      y[o] = act(l.activation, s);
    }
    at += std::size_t(l.out) * l.in + l.out;
    x = y;
  }
  std::vector<double> pos(n3);
  for (std::size_t i = 0; i < n3; ++i) {
    double p = double(N0[i]) + m.corr_mean[i];
    for (int s = 0; s < 52; ++s) p += double(w[s]) * D(s, Eigen::Index(i));
    for (std::uint32_t k = 0; k < m.k(); ++k) p += x[k] * m.corr_basis(k, Eigen::Index(i));
    pos[i] = p;
  }
  return pos;
}

std::vector<float> random_weights(Random& rnd, double zero_share = 0.3) {
  std::vector<float> w(52);
  for (auto& x : w) x = rnd.chance(zero_share) ? 0.0f : rnd.uniform(0.0f, 1.0f);
  w[3] = 1.0f;
  return w;
}

double max_error(const float* got, const std::vector<double>& want) {
  double e = 0;
  for (std::size_t i = 0; i < want.size(); ++i) e = std::max(e, std::abs(double(got[i]) - want[i]));
  return e;
}

std::vector<double> offsets(const ModelFile& m) {
  return {m.matnorm_offset.data(), m.matnorm_offset.data() + m.matnorm_offset.size()};
}

class InferFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = temp_dir();
    file = synthetic_model(SyntheticSpec{});
    path = (dir / "model.sdm").string();
    file.write(path);
    bytes = read_bytes(path);
  }
  void TearDown() override { fs::remove_all(dir); }

  /// Writes `b` and expects ModelFile::read to throw an Error whose section is `section` and
  /// whose message contains `text`.
  void expect_error(const std::string& b, const std::string& section, const std::string& text) {
    const std::string bad = (dir / "bad.sdm").string();
    write_bytes(bad, b);
    try {
      Model::load(bad);
      ADD_FAILURE() << "loaded a bad file (expected an error in section " << section << ")";
    } catch (const Error& e) {
      EXPECT_EQ(e.section(), section) << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }

  fs::path dir;
  ModelFile file;
  std::string path, bytes;
};

// A fused kernel's pieces against a plain context of the same model: its blocked rig equals the
// sparse rig bitwise (same sums in the same order), its U c the plain correction to 1e-5 mm.
void expect_fused_pieces_match(Context& fused, Context& plain, const std::vector<float>& w, std::size_t num_vertices) {
  std::vector<float> rig_blocked(3 * num_vertices), rig_sparse(3 * num_vertices);
  fused.linear_rig_blocked(w.data(), rig_blocked.data());
  plain.linear_rig_sparse(w.data(), rig_sparse.data());
  EXPECT_EQ(rig_blocked, rig_sparse);
  std::vector<float> corr_fused(3 * num_vertices, 0.0f), corr_plain(3 * num_vertices, 0.0f);
  fused.add_correction(fused.correction_coefficients(w.data()), corr_fused.data());
  plain.add_correction(plain.correction_coefficients(w.data()), corr_plain.data());
  EXPECT_LT(max_error(corr_fused.data(), std::vector<double>(corr_plain.begin(), corr_plain.end())), 1e-5);
}

}  // namespace

TEST_F(InferFile, WriteReadWriteIsBitwiseIdentical) {
  const ModelFile back = ModelFile::read(path);
  const std::string again = (dir / "again.sdm").string();
  back.write(again);
  EXPECT_EQ(read_bytes(again), bytes);
  EXPECT_EQ(back.blendshape_names, file.blendshape_names);
  EXPECT_EQ(back.material_names, file.material_names);
  EXPECT_EQ(back.training_json, file.training_json);
  EXPECT_EQ(back.created_by, file.created_by);
  EXPECT_TRUE(back.rig_deltas == file.rig_deltas);
  EXPECT_TRUE(back.hyper.back().W == file.hyper.back().W);
  EXPECT_FALSE(fs::exists(again + ".tmp"));
}

TEST_F(InferFile, UnknownSectionsAreSkipped) {
  std::string b = bytes;
  const std::string extra = std::string("FUTURE  ") + std::string("\x05\0\0\0\0\0\0\0", 8) + "hello";
  b.insert(16, extra);
  put_u32(b, 12, 9);
  const std::string p = (dir / "future.sdm").string();
  write_bytes(p, b);
  EXPECT_NO_THROW(Model::load(p));
}

TEST_F(InferFile, TruncatedFilesAreErrors) {
  for (std::size_t cut : {std::size_t(0), std::size_t(10), std::size_t(20), std::size_t(40), bytes.size() / 3,
                          bytes.size() / 2, bytes.size() - 9, bytes.size() - 1}) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    const std::string bad = (dir / "cut.sdm").string();
    write_bytes(bad, bytes.substr(0, cut));
    try {
      Model::load(bad);
      ADD_FAILURE() << "loaded a truncated file";
    } catch (const Error& e) {
      EXPECT_FALSE(e.section().empty()) << e.what();
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
}

TEST_F(InferFile, WrongMagicAndVersionAreErrors) {
  std::string b = bytes;
  b[0] = 'X';
  expect_error(b, "header", "magic");
  b = bytes;
  put_u32(b, 8, 4);
  expect_error(b, "header", "versions 1 to 3");
}

TEST_F(InferFile, NonFiniteValuesAreErrorsNamingTheSection) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uint32_t u;
  std::memcpy(&u, &nan, 4);
  std::string b = bytes;
  put_u32(b, section_at(b, "RIG") + 16 + 4 * 5, u);
  expect_error(b, "RIG", "neutral[5]");
  b = bytes;
  put_u32(b, section_at(b, "HYPER") + 16 + 4 + 12, u);  // L, then layer 0's in/out/activation
  expect_error(b, "HYPER", "layer 0 W[0]");
  b = bytes;
  const double inf = std::numeric_limits<double>::infinity();
  std::uint64_t u8;
  std::memcpy(&u8, &inf, 8);
  put_u64(b, section_at(b, "MATNORM") + 16 + 4, u8);
  expect_error(b, "MATNORM", "offset[0]");
}

TEST_F(InferFile, IndexOutOfRangeIsAnError) {
  std::string b = bytes;
  put_u32(b, section_at(b, "TOPO") + 16 + 8 + 4, file.num_vertices);  // face 0, corner 1
  expect_error(b, "TOPO", "faces[0][1]");
}

TEST_F(InferFile, SectionSizeMismatchIsAnError) {
  // CORR claims 4 more bytes than its fields use
  std::string b = bytes;
  std::size_t at = section_at(b, "CORR");
  put_u64(b, at + 8, get_u64(b, at + 8) + 4);
  b.insert(at + 16 + get_u64(b, at + 8) - 4, std::string(4, '\0'));
  expect_error(b, "CORR", "size mismatch");
  // MATNORM claims 8 fewer bytes than D_mat needs
  b = bytes;
  at = section_at(b, "MATNORM");
  put_u64(b, at + 8, get_u64(b, at + 8) - 8);
  b.erase(at + 16 + get_u64(b, at + 8), 8);
  expect_error(b, "MATNORM", "size mismatch");
  // a missing section (its tag renamed, so it is skipped as unknown)
  b = bytes;
  b.replace(section_at(b, "MAIN"), 8, "NIAM    ");
  expect_error(b, "MAIN", "missing");
}

TEST_F(InferFile, CorruptBytesGiveTheLibrarysErrorOrAValidModel) {
  // Any byte of the file replaced: the reader either throws Error or returns a model that
  // passes validation; it never crashes nor throws anything else.
  Random rnd(99);
  int errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string b = bytes;
    const std::size_t at = trial < 150 ? rnd.below(400) : rnd.below(std::uint32_t(b.size()));  // headers often
    b[at] = char(rnd.below(256));
    const std::string bad = (dir / "corrupt.sdm").string();
    write_bytes(bad, b);
    try {
      Model::load(bad);
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 50);
}

TEST_F(InferFile, InconsistentSizesAreErrors) {
  ModelFile m = file;
  m.main.back().out = m.k() + 1;
  EXPECT_THROW(m.write((dir / "x.sdm").string()), Error);
  EXPECT_FALSE(fs::exists(dir / "x.sdm"));
  m = file;
  m.hyper.front().W.conservativeResize(m.hyper.front().W.rows(), m.hyper.front().W.cols() + 1);
  try {
    m.validate("m");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.section(), "HYPER");
    EXPECT_NE(std::string(e.what()).find("D_id + D_mat"), std::string::npos) << e.what();
  }
  m = file;
  m.blendshape_names.pop_back();
  EXPECT_THROW(m.validate("m"), Error);
}

TEST(InferRig, EvaluateMatchesTheReference) {
  const ModelFile m = synthetic_model(SyntheticSpec{});
  const auto model = Model::from_file(m);
  Context ctx(model);
  EXPECT_EQ(model->correction_kernel(), CorrectionKernel::dense);
  Random rnd(11);
  for (int frame = 0; frame < 5; ++frame) {
    const auto w = random_weights(rnd);
    const double e = max_error(ctx.evaluate(w), reference_positions(m, m.rig_neutral, m.rig_deltas, offsets(m), w));
    EXPECT_LT(e, 1e-5) << "frame " << frame;
  }
  // another identity and material
  Eigen::VectorXf N0;
  MatrixXfR D;
  softdeca::infer::testing::random_identity(rnd, m.num_vertices, 0.05, N0, D);
  ctx.set_identity(N0, D);
  ctx.set_material({{"layer2.youngs_kpa", 7.5}, {"layer5.youngs_kpa", 2.0}});
  std::vector<double> p = offsets(m);
  p[2] = 7.5;
  p[5] = 2.0;
  EXPECT_EQ(ctx.material(), p);
  const auto w = random_weights(rnd);
  EXPECT_LT(max_error(ctx.evaluate(w), reference_positions(m, N0, D, p, w)), 1e-5);
  EXPECT_NEAR(ctx.rig_density(), 0.05, 0.01);
}

// Rig pruning: rows at most the threshold go; the reported bound is max_v sum_s |d_sv| of the
// dropped rows and the positions stay within it of the unpruned rig's; 0 keeps every non-zero
// row; a bad threshold is an error (C and C++).
TEST(InferRig, RigPruningDropsSmallRowsWithinTheReportedBound) {
  const ModelFile m = synthetic_model(SyntheticSpec{});
  const auto model = Model::from_file(m);
  Random rnd(21);
  Eigen::VectorXf N0;
  MatrixXfR D;
  softdeca::infer::testing::random_identity(rnd, m.num_vertices, 0.05, N0, D);
  // noise of up to 1e-3 mm on every zero row (as differences of float32 skins have)
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> noise(-1e-3f, 1e-3f);
  std::vector<double> dropped(m.num_vertices, 0.0);
  for (Eigen::Index s = 0; s < D.rows(); ++s)
    for (std::uint32_t v = 0; v < m.num_vertices; ++v)
      if (D.block(s, 3 * v, 1, 3).cwiseAbs().maxCoeff() == 0.0f) {
        for (int c = 0; c < 3; ++c) D(s, 3 * v + c) = noise(gen);
        dropped[v] += double(D.block(s, 3 * v, 1, 3).cast<double>().norm());
      }
  Context exact(model), pruned(model);
  exact.set_rig_threshold(0.0f);
  exact.set_identity(N0, D);
  EXPECT_EQ(exact.rig_prune_bound_mm(), 0.0);
  EXPECT_GT(exact.rig_density(), 0.99);
  EXPECT_EQ(pruned.rig_threshold(), Context::kDefaultRigThreshold);
  pruned.set_rig_threshold(1e-3f);
  pruned.set_identity(N0, D);
  EXPECT_NEAR(pruned.rig_density(), 0.05, 0.01);
  const double bound = *std::max_element(dropped.begin(), dropped.end());
  EXPECT_NEAR(pruned.rig_prune_bound_mm(), bound, 1e-9 * bound);
  for (int frame = 0; frame < 3; ++frame) {
    const auto w = random_weights(rnd, 0.0);
    const Eigen::VectorXf a = Eigen::Map<const Eigen::VectorXf>(exact.evaluate(w), 3 * m.num_vertices);
    const Eigen::VectorXf b = Eigen::Map<const Eigen::VectorXf>(pruned.evaluate(w), 3 * m.num_vertices);
    double worst = 0;
    for (std::uint32_t v = 0; v < m.num_vertices; ++v) worst = std::max(worst, double((a - b).segment<3>(3 * v).norm()));
    EXPECT_GT(worst, 0.0);
    EXPECT_LE(worst, bound + 1e-4);
  }
  EXPECT_THROW(pruned.set_rig_threshold(-1.0f), Error);
  EXPECT_THROW(pruned.set_rig_threshold(std::nanf("")), Error);
  sdi_model* cm = nullptr;
  const std::string path = (temp_dir() / "prune.sdm").string();
  m.write(path);
  char err[256];
  ASSERT_EQ(sdi_model_load(path.c_str(), &cm, err, sizeof err), SDI_OK) << err;
  sdi_context* cc = sdi_context_create(cm);
  EXPECT_NE(sdi_set_rig_threshold(cc, -1.0f), SDI_OK);
  ASSERT_EQ(sdi_set_rig_threshold(cc, 1e-3f), SDI_OK);
  ASSERT_EQ(sdi_set_identity(cc, N0.data(), D.data()), SDI_OK);
  EXPECT_EQ(sdi_rig_prune_bound(cc), pruned.rig_prune_bound_mm());
  EXPECT_EQ(sdi_rig_prune_bound(nullptr), -1.0);
  sdi_context_free(cc);
  sdi_model_free(cm);
  fs::remove(path);
}

TEST(InferRig, EveryActivationMatchesTheReference) {
  for (auto [h, f] : {std::pair{Activation::relu, Activation::relu}, std::pair{Activation::tanh, Activation::silu},
                      std::pair{Activation::identity, Activation::identity}}) {
    SyntheticSpec spec;
    spec.hyper_hidden_act = h;
    spec.main_hidden_act = f;
    const ModelFile m = synthetic_model(spec);
    Context ctx(Model::from_file(m));
    Random rnd(17);
    const auto w = random_weights(rnd);
    EXPECT_LT(max_error(ctx.evaluate(w), reference_positions(m, m.rig_neutral, m.rig_deltas, offsets(m), w)), 1e-5)
        << "activations " << int(h) << " " << int(f);
  }
}

TEST(InferRig, EveryCorrectionKernelMatchesTheReference) {
  SyntheticSpec local;
  local.corr_support = 0.2;  // zero outside 20 % of the vertices: the support kernel
  SyntheticSpec windows;
  windows.corr_window = 0.1;  // each basis vector on its own 10 % of the vertices: sparse
  windows.K = 16;
  const ModelFile ml = synthetic_model(local), mw = synthetic_model(windows);
  EXPECT_EQ(Model::from_file(ml)->correction_kernel(), CorrectionKernel::support);
  EXPECT_NEAR(double(Model::from_file(ml)->correction_support().size()) / ml.num_vertices, 0.2, 0.06);
  EXPECT_EQ(Model::from_file(mw)->correction_kernel(), CorrectionKernel::sparse);
  EXPECT_NEAR(Model::from_file(mw)->correction_density(), 0.1, 0.01);
  Random rnd(3);
  const auto w = random_weights(rnd);
  for (const ModelFile* m : {&ml, &mw}) {
    const auto want = reference_positions(*m, m->rig_neutral, m->rig_deltas, offsets(*m), w);
    for (auto kernel : {CorrectionKernel::dense, CorrectionKernel::support, CorrectionKernel::sparse}) {
      Context ctx(Model::from_file(*m, "m", kernel));
      EXPECT_EQ(ctx.model().correction_kernel(), kernel);
      EXPECT_LT(max_error(ctx.evaluate(w), want), 1e-5) << "kernel " << int(kernel);
    }
  }
}

// An int16 basis (format version 2): quantize_basis_i16 moves each value by at most half its
// row's step; the file round-trips bitwise, a float32 model stays version 1; the automatic
// kernel stays float for this small model and every kernel equals the reference on the quantized values; a value
// off the grid and support_i16 on a float32 basis are errors.
TEST(InferRig, Int16BasisRoundTripsAndEveryKernelMatches) {
  const fs::path dir = temp_dir();
  for (double support : {0.2, 1.0}) {  // 300 support rows (one padded block), 1500 (four blocks)
    SyntheticSpec spec;
    spec.corr_support = support;
    ModelFile m = synthetic_model(spec);
    const std::string f32_path = (dir / "f32.sdm").string();
    m.write(f32_path);
    EXPECT_EQ(get_u64(read_bytes(f32_path), 8) & 0xFFFFFFFFu, 1u);
    EXPECT_THROW(Model::from_file(m, "m", CorrectionKernel::support_i16), Error);
    EXPECT_THROW(Model::from_file(m, "m", CorrectionKernel::fused_i16), Error);
    const MatrixXfR before = m.corr_basis;
    m.corr_scale = quantize_basis_i16(m.corr_basis);
    for (Eigen::Index k = 0; k < m.corr_basis.rows(); ++k) {
      EXPECT_FLOAT_EQ(m.corr_scale[k], before.row(k).cwiseAbs().maxCoeff() / 32767.0f);
      EXPECT_LE((m.corr_basis.row(k) - before.row(k)).cwiseAbs().maxCoeff(), 0.51f * m.corr_scale[k]);  // half a step, plus float rounding
    }
    const std::string path = (dir / "i16.sdm").string(), again = (dir / "i16-again.sdm").string();
    m.write(path);
    const std::string bytes = read_bytes(path);
    EXPECT_EQ(get_u64(bytes, 8) & 0xFFFFFFFFu, 2u);
    EXPECT_LT(bytes.size(), read_bytes(f32_path).size());
    const ModelFile back = ModelFile::read(path);
    EXPECT_TRUE(back.corr_basis == m.corr_basis);
    EXPECT_TRUE(back.corr_scale == m.corr_scale);
    back.write(again);
    EXPECT_EQ(read_bytes(again), bytes);
    // an int16 basis whose rows are not sparse: automatic takes the fused pass
    EXPECT_EQ(Model::load(path)->correction_kernel(), CorrectionKernel::fused_i16);
    Random rnd(13);
    const auto w = random_weights(rnd);
    const auto want = reference_positions(m, m.rig_neutral, m.rig_deltas, offsets(m), w);
    for (auto kernel : {CorrectionKernel::dense, CorrectionKernel::support, CorrectionKernel::sparse,
                        CorrectionKernel::support_i16, CorrectionKernel::fused_i16}) {
      Context ctx(Model::load(path, kernel));
      EXPECT_EQ(ctx.model().correction_kernel(), kernel);
      EXPECT_LT(max_error(ctx.evaluate(w), want), 1e-5) << "kernel " << int(kernel) << " support " << support;
    }
    // fused_i16's pieces: its blocked rig equals the sparse rig bitwise (same sums in the same
    // order), its U c alone the reference correction; another identity re-blocks the rig.
    Context fused(Model::load(path, CorrectionKernel::fused_i16)), plain(Model::load(path, CorrectionKernel::support_i16));
    expect_fused_pieces_match(fused, plain, w, m.num_vertices);
    std::vector<float> rig_blocked(3 * m.num_vertices);
    EXPECT_THROW(plain.linear_rig_blocked(w.data(), rig_blocked.data()), Error);
    const MatrixXfR other_deltas = 0.5f * m.rig_deltas;
    fused.set_identity(m.rig_neutral, other_deltas);
    EXPECT_LT(max_error(fused.evaluate(w), reference_positions(m, m.rig_neutral, other_deltas, offsets(m), w)), 1e-5)
        << "support " << support;
    ModelFile off = m;
    off.corr_basis(0, 3) += 0.3f * off.corr_scale[0];
    EXPECT_THROW(off.validate("off"), Error);
    off = m;
    off.corr_scale[1] = -1.0f;
    EXPECT_THROW(off.validate("off"), Error);
  }
}

// The chunked tile layout (64-row chunks, each chunk's K vectors one after the other): the int16
// and bfloat16 tile products equal a double-precision sum for every chunk width (8 .. 64 rows)
// and K = 1 .. 9, so every register-count branch of the AVX2 versions is taken.
TEST(InferRig, TileProductsEqualTheSumForEveryChunkWidth) {
  Random rnd(5);
  for (std::size_t K = 1; K <= 9; K += 4)
    for (std::size_t R = 16; R <= 208; R += 16) {
      std::vector<std::int16_t> q(K * R), b(K * R);
      std::vector<float> a(K), y(R), yb(R);
      std::vector<double> want(R, 0.0), want_b(R, 0.0);
      for (auto& x : a) x = rnd.uniform(-2.0f, 2.0f);
      for (std::size_t k = 0; k < K; ++k)
        for (std::size_t i = 0; i < R; ++i) {
          const std::size_t at = softdeca::infer::detail::i16_tile_index(k, i, K, R);
          q[at] = std::int16_t(rnd.uniform(-32767.0f, 32767.0f));
          MatrixXfR one(1, 1);
          one(0, 0) = rnd.uniform(-3.0f, 3.0f);
          quantize_basis_bf16(one);
          std::uint32_t u;
          std::memcpy(&u, &one(0, 0), 4);
          b[at] = std::int16_t(std::uint16_t(u >> 16));
          want[i] += double(a[k]) * q[at];
          want_b[i] += double(a[k]) * one(0, 0);
        }
      softdeca::infer::detail::i16_tile_sums(q.data(), a.data(), K, R, y.data());
      softdeca::infer::detail::bf16_tile_sums(b.data(), a.data(), K, R, yb.data());
      for (std::size_t i = 0; i < R; ++i) {
        EXPECT_NEAR(y[i], want[i], 1e-6 * 32767.0 * 2.0 * double(K)) << "K " << K << " R " << R << " row " << i;
        EXPECT_NEAR(yb[i], want_b[i], 1e-5 * double(K)) << "K " << K << " R " << R << " row " << i;
      }
    }
}

// A bfloat16 basis (format version 3): quantize_basis_bf16 moves each value by at most 2^-8 of
// itself and leaves the lower 16 bits zero; the file round-trips bitwise; automatic takes
// fused_bf16, which equals the reference (and the float kernels) on the stored values; its
// blocked rig is the sparse rig bitwise; the int16 kernels refuse it, fused_bf16 refuses other
// bases; a value with low bits set, scales beside a bfloat16 basis and encoding 2 in a version-2
// file are errors.
TEST(InferRig, Bfloat16BasisRoundTripsAndTheFusedPassMatches) {
  const fs::path dir = temp_dir();
  for (double support : {0.2, 1.0}) {
    SyntheticSpec spec;
    spec.corr_support = support;
    ModelFile m = synthetic_model(spec);
    EXPECT_THROW(Model::from_file(m, "m", CorrectionKernel::fused_bf16), Error);
    const MatrixXfR before = m.corr_basis;
    const float change = quantize_basis_bf16(m.corr_basis);
    m.corr_bfloat16 = true;
    EXPECT_GT(change, 0.0f);
    EXPECT_FLOAT_EQ(change, (m.corr_basis - before).cwiseAbs().maxCoeff());
    for (Eigen::Index i = 0; i < m.corr_basis.size(); ++i) {
      std::uint32_t u;
      std::memcpy(&u, m.corr_basis.data() + i, 4);
      ASSERT_EQ(u & 0xFFFFu, 0u);
      ASSERT_LE(std::abs(m.corr_basis.data()[i] - before.data()[i]), std::ldexp(std::abs(before.data()[i]), -8));
    }
    const std::string path = (dir / "bf16.sdm").string(), again = (dir / "bf16-again.sdm").string();
    m.write(path);
    const std::string bytes = read_bytes(path);
    EXPECT_EQ(get_u64(bytes, 8) & 0xFFFFFFFFu, 3u);
    const ModelFile back = ModelFile::read(path);
    EXPECT_TRUE(back.corr_bfloat16);
    EXPECT_EQ(back.corr_scale.size(), 0);
    EXPECT_TRUE(back.corr_basis == m.corr_basis);
    back.write(again);
    EXPECT_EQ(read_bytes(again), bytes);
    EXPECT_EQ(Model::load(path)->correction_kernel(), CorrectionKernel::fused_bf16);
    EXPECT_THROW(Model::load(path, CorrectionKernel::fused_i16), Error);
    EXPECT_THROW(Model::load(path, CorrectionKernel::support_i16), Error);
    Random rnd(17);
    const auto w = random_weights(rnd);
    const auto want = reference_positions(m, m.rig_neutral, m.rig_deltas, offsets(m), w);
    for (auto kernel : {CorrectionKernel::dense, CorrectionKernel::support, CorrectionKernel::sparse,
                        CorrectionKernel::fused_bf16}) {
      Context ctx(Model::load(path, kernel));
      EXPECT_LT(max_error(ctx.evaluate(w), want), 1e-5) << "kernel " << int(kernel) << " support " << support;
    }
    Context fused(Model::load(path)), plain(Model::load(path, CorrectionKernel::support));
    expect_fused_pieces_match(fused, plain, w, m.num_vertices);
    const MatrixXfR other_deltas = 0.5f * m.rig_deltas;
    fused.set_identity(m.rig_neutral, other_deltas);
    EXPECT_LT(max_error(fused.evaluate(w), reference_positions(m, m.rig_neutral, other_deltas, offsets(m), w)), 1e-5);
    ModelFile off = m;
    off.corr_basis(0, 3) = std::nextafter(off.corr_basis(0, 3), 1e9f);
    EXPECT_THROW(off.validate("off"), Error);
    off = m;
    off.corr_scale = Eigen::VectorXf::Ones(m.k());
    EXPECT_THROW(off.validate("off"), Error);
    std::string v2 = bytes;
    const std::uint32_t two = 2;
    std::memcpy(&v2[8], &two, 4);
    const std::string v2_path = (dir / "bf16-v2.sdm").string();
    { std::ofstream(v2_path, std::ios::binary) << v2; }
    try {
      Model::load(v2_path);
      ADD_FAILURE() << "loaded encoding 2 in a version-2 file";
    } catch (const Error& e) {
      EXPECT_EQ(e.section(), "CORR") << e.what();
      EXPECT_NE(std::string(e.what()).find("encoding"), std::string::npos) << e.what();
    }
  }
}

TEST(InferRig, BadWeightsAreErrorsAndLeaveTheContextUsable) {
  const auto model = Model::from_file(synthetic_model(SyntheticSpec{}));
  Context ctx(model);
  std::vector<float> w(52, 0.5f);
  const std::vector<float> good(ctx.evaluate(w), ctx.evaluate(w) + 3 * model->num_vertices());
  EXPECT_THROW(ctx.evaluate(w.data(), 51), Error);
  EXPECT_THROW(ctx.evaluate(nullptr, 52), Error);
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), 1.5f, -0.1f, std::numeric_limits<float>::infinity()}) {
    auto v = w;
    v[24] = bad;
    try {
      ctx.evaluate(v);
      ADD_FAILURE() << "accepted weight " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("weights[24] (jawOpen)"), std::string::npos) << e.what();
    }
  }
  w[0] = 1.0f + 1e-7f;  // within the tolerance of 1e-6
  EXPECT_NO_THROW(ctx.evaluate(w));
  w[0] = 0.5f;
  const float* again = ctx.evaluate(w);
  EXPECT_TRUE(std::equal(good.begin(), good.end(), again));
  EXPECT_THROW(ctx.set_material({{"nonsense", 1.0}}), Error);
  EXPECT_THROW(ctx.set_material(std::vector<double>(3, 1.0)), Error);
  EXPECT_THROW(ctx.set_material({std::numeric_limits<double>::quiet_NaN(), 1, 1, 1, 1, 1, 1, 1}), Error);
  Eigen::VectorXf N0 = model->file().rig_neutral;
  N0[7] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(ctx.set_identity(N0, model->file().rig_deltas), Error);
  EXPECT_THROW(ctx.set_identity(N0.head(9), model->file().rig_deltas), Error);
}

TEST(InferRig, ShapeNamesAcceptTheCommonSpellings) {
  const auto model = Model::from_file(synthetic_model(SyntheticSpec{}));
  EXPECT_EQ(model->shape_index("eyeBlinkLeft"), 8);
  EXPECT_EQ(model->shape_index("EyeBlinkLeft"), 8);
  EXPECT_EQ(model->shape_index("eyeBlink_L"), 8);
  EXPECT_EQ(model->shape_index("eyeblinkleft"), 8);
  EXPECT_EQ(model->shape_index("mouthSmile_R"), 44);
  EXPECT_EQ(model->shape_index("JawOpen"), 24);
  EXPECT_EQ(model->shape_index("HeadYaw"), -1);
  EXPECT_EQ(model->shape_index(""), -1);
  EXPECT_EQ(model->material_index("layer3.youngs_kpa"), 3);
  EXPECT_EQ(model->material_index("nonsense"), -1);
}

TEST(InferRig, CAndCppApisAgreeBitwise) {
  const fs::path dir = temp_dir();
  const ModelFile m = synthetic_model(SyntheticSpec{});
  const std::string path = (dir / "c.sdm").string();
  m.write(path);
  char err[512];
  sdi_model* cm = nullptr;
  ASSERT_EQ(sdi_model_load(path.c_str(), &cm, err, sizeof err), SDI_OK) << err;
  sdi_context* cc = sdi_context_create(cm);
  ASSERT_NE(cc, nullptr);
  EXPECT_EQ(sdi_num_vertices(cm), m.num_vertices);
  EXPECT_EQ(sdi_num_faces(cm), std::uint32_t(m.faces.rows()));
  EXPECT_EQ(sdi_num_materials(cm), m.d_mat());
  EXPECT_EQ(std::memcmp(sdi_faces(cm), m.faces.data(), sizeof(std::uint32_t) * m.faces.size()), 0);
  EXPECT_STREQ(sdi_blendshape_name(cm, 24), "jawOpen");
  EXPECT_EQ(sdi_blendshape_name(cm, 52), nullptr);
  EXPECT_EQ(sdi_shape_index(cm, "jaw_open"), 24);
  EXPECT_EQ(sdi_shape_index(cm, "nothing"), -1);

  Context ctx(Model::load(path));
  Random rnd(5);
  Eigen::VectorXf N0;
  MatrixXfR D;
  softdeca::infer::testing::random_identity(rnd, m.num_vertices, 0.1, N0, D);
  ctx.set_identity(N0, D);
  ASSERT_EQ(sdi_set_identity(cc, N0.data(), D.data()), SDI_OK) << sdi_last_error(cc);
  const std::vector<double> p = {2, 3, 4, 5, 6, 7, 8, 9};
  ctx.set_material(p);
  ASSERT_EQ(sdi_set_material(cc, p.data(), p.size()), SDI_OK);
  std::vector<float> out(3 * m.num_vertices);
  for (int frame = 0; frame < 3; ++frame) {
    const auto w = random_weights(rnd);
    ASSERT_EQ(sdi_evaluate(cc, w.data(), 52, out.data()), SDI_OK) << sdi_last_error(cc);
    const float* cpp = ctx.evaluate(w);
    EXPECT_EQ(std::memcmp(out.data(), cpp, out.size() * sizeof(float)), 0) << "frame " << frame;
  }
  // errors come back as codes and messages
  std::vector<float> w(52, 0.0f);
  w[1] = 1.5f;
  EXPECT_NE(sdi_evaluate(cc, w.data(), 52, out.data()), SDI_OK);
  EXPECT_NE(std::string(sdi_last_error(cc)).find("expected a finite number in 0..1"), std::string::npos);
  EXPECT_NE(sdi_evaluate(cc, w.data(), 12, out.data()), SDI_OK);
  EXPECT_NE(sdi_set_material(cc, p.data(), 2), SDI_OK);
  EXPECT_NE(sdi_set_identity_file(cc, (dir / "absent.sdrig").string().c_str()), SDI_OK);
  EXPECT_NE(sdi_evaluate(nullptr, w.data(), 52, out.data()), SDI_OK);
  sdi_model* none = nullptr;
  EXPECT_NE(sdi_model_load((dir / "absent.sdm").string().c_str(), &none, err, sizeof err), SDI_OK);
  EXPECT_EQ(none, nullptr);
  EXPECT_NE(std::string(err).find("cannot open"), std::string::npos) << err;
  sdi_context_free(cc);
  sdi_model_free(cm);
  fs::remove_all(dir);
}

TEST(InferRig, IdentityFileRoundTripsAndSetsTheSameRig) {
  const fs::path dir = temp_dir();
  const auto model = Model::from_file(synthetic_model(SyntheticSpec{}));
  Random rnd(9);
  IdentityFile id;
  id.name = "identity \"7\"";
  softdeca::infer::testing::random_identity(rnd, model->num_vertices(), 0.1, id.neutral, id.deltas);
  const std::string path = (dir / "id.sdrig").string();
  id.write(path);
  const IdentityFile back = IdentityFile::read(path);
  EXPECT_EQ(back.name, id.name);
  EXPECT_TRUE(back.neutral == id.neutral);
  EXPECT_TRUE(back.deltas == id.deltas);
  back.write((dir / "again.sdrig").string());
  EXPECT_EQ(read_bytes(dir / "again.sdrig"), read_bytes(path));

  Context a(model), b(model);
  a.set_identity(id);
  b.set_identity_file(path);
  const auto w = random_weights(rnd);
  const std::vector<float> pa(a.evaluate(w), a.evaluate(w) + 3 * model->num_vertices());
  EXPECT_TRUE(std::equal(pa.begin(), pa.end(), b.evaluate(w)));

  // wrong vertex count, wrong magic, truncated
  IdentityFile small = id;
  small.neutral.conservativeResize(30);
  small.deltas.conservativeResize(52, 30);
  small.write((dir / "small.sdrig").string());
  EXPECT_THROW(b.set_identity_file((dir / "small.sdrig").string()), Error);
  std::string bytes = read_bytes(path);
  write_bytes(dir / "cut.sdrig", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(IdentityFile::read((dir / "cut.sdrig").string()), Error);
  bytes[2] = 'X';
  write_bytes(dir / "magic.sdrig", bytes);
  EXPECT_THROW(IdentityFile::read((dir / "magic.sdrig").string()), Error);
  fs::remove_all(dir);
}

TEST(InferRig, ContextsInTwoThreadsMatchOneThread) {
  const auto model = Model::from_file(synthetic_model(SyntheticSpec{}));
  Random rnd(21);
  std::vector<std::vector<float>> frames;
  for (int f = 0; f < 50; ++f) frames.push_back(random_weights(rnd));
  Eigen::VectorXf N0;
  MatrixXfR D;
  softdeca::infer::testing::random_identity(rnd, model->num_vertices(), 0.1, N0, D);
  const std::size_t n3 = 3 * model->num_vertices();

  auto run = [&](int which, std::vector<float>& out) {
    Context ctx(model);
    if (which == 1) {
      ctx.set_identity(N0, D);
      ctx.set_material({{"layer0.youngs_kpa", 3.0}});
    }
    out.clear();
    for (const auto& w : frames) out.insert(out.end(), ctx.evaluate(w), ctx.evaluate(w) + n3);
  };
  std::vector<float> serial0, serial1, thread0, thread1;
  run(0, serial0);
  run(1, serial1);
  std::thread t0([&] { run(0, thread0); });
  std::thread t1([&] { run(1, thread1); });
  t0.join();
  t1.join();
  EXPECT_EQ(thread0, serial0);
  EXPECT_EQ(thread1, serial1);
  EXPECT_NE(serial0, serial1);
}
