// A random but seeded model for the tests and the benchmark: ARKit names, V vertices, sparse
// rig deltas, an orthonormal identity PCA, a (possibly local) correction basis, a 2-layer
// hypernetwork and a 2-layer per-frame network.
#pragma once

#include <random>
#include <string>
#include <vector>

#include <Eigen/QR>

#include "softdeca/infer/model_file.hpp"

namespace softdeca::infer::testing {

inline const std::vector<std::string>& arkit_names() {
  static const std::vector<std::string> names = {
      "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
      "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "eyeBlinkLeft", "eyeBlinkRight",
      "eyeLookDownLeft", "eyeLookDownRight", "eyeLookInLeft", "eyeLookInRight", "eyeLookOutLeft",
      "eyeLookOutRight", "eyeLookUpLeft", "eyeLookUpRight", "eyeSquintLeft", "eyeSquintRight",
      "eyeWideLeft", "eyeWideRight", "jawForward", "jawLeft", "jawOpen", "jawRight", "mouthClose",
      "mouthDimpleLeft", "mouthDimpleRight", "mouthFrownLeft", "mouthFrownRight", "mouthFunnel",
      "mouthLeft", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthPressLeft", "mouthPressRight",
      "mouthPucker", "mouthRight", "mouthRollLower", "mouthRollUpper", "mouthShrugLower",
      "mouthShrugUpper", "mouthSmileLeft", "mouthSmileRight", "mouthStretchLeft",
      "mouthStretchRight", "mouthUpperUpLeft", "mouthUpperUpRight", "noseSneerLeft",
      "noseSneerRight", "tongueOut"};
  return names;
}

struct SyntheticSpec {
  std::uint32_t V = 500, K = 8, d_id = 4, d_mat = 8, hyper_hidden = 16, main_hidden = 32;
  double rig_density = 0.2;      ///< share of (shape, vertex) delta rows that are non-zero
  double corr_support = 1.0;     ///< share of vertices where the correction is non-zero
  double corr_window = 1.0;      ///< share of vertices (one window each) a basis vector spans
  Activation hyper_hidden_act = Activation::silu, main_hidden_act = Activation::tanh;
  unsigned seed = 7;
};

class Random {
 public:
  explicit Random(unsigned seed) : gen_(seed) {}
  float uniform(float a, float b) { return std::uniform_real_distribution<float>(a, b)(gen_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(gen_) < p; }
  std::uint32_t below(std::uint32_t n) { return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(gen_); }
  MatrixXfR matrix(Eigen::Index r, Eigen::Index c, float a) {
    MatrixXfR m(r, c);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = uniform(-a, a);
    return m;
  }
  Eigen::VectorXf vector(Eigen::Index n, float a, float b) {
    Eigen::VectorXf v(n);
    for (Eigen::Index i = 0; i < n; ++i) v[i] = uniform(a, b);
    return v;
  }

 private:
  std::mt19937 gen_;
};

/// Neutral (3V) and deltas (52 by 3V) of a random identity with the given delta density.
inline void random_identity(Random& rnd, std::uint32_t V, double density, Eigen::VectorXf& neutral,
                            MatrixXfR& deltas) {
  neutral = rnd.vector(3 * Eigen::Index(V), -5.0f, 5.0f);
  deltas = MatrixXfR::Zero(52, 3 * Eigen::Index(V));
  for (Eigen::Index s = 0; s < 52; ++s)
    for (Eigen::Index v = 0; v < V; ++v)
      if (rnd.chance(density))
        for (int j = 0; j < 3; ++j) deltas(s, 3 * v + j) = rnd.uniform(-0.5f, 0.5f);
}

inline ModelFile synthetic_model(const SyntheticSpec& spec) {
  Random rnd(spec.seed);
  ModelFile m;
  const Eigen::Index V = spec.V, n3 = 3 * V;
  m.blendshape_names = arkit_names();
  for (std::uint32_t j = 0; j < spec.d_mat; ++j) m.material_names.push_back("layer" + std::to_string(j) + ".youngs_kpa");
  m.created_by = "softdeca_infer tests (synthetic)";
  m.training_json = "{\"samples\":12,\"val_rmse_mm\":0.25,\"note\":\"synthetic \\\"model\\\"\"}";
  m.num_vertices = spec.V;
  m.faces.resize(V, 3);
  for (Eigen::Index f = 0; f < V; ++f)
    for (int c = 0; c < 3; ++c) m.faces(f, c) = rnd.below(spec.V);
  random_identity(rnd, spec.V, spec.rig_density, m.rig_neutral, m.rig_deltas);

  m.idpca_mean = m.rig_neutral + rnd.vector(n3, -0.5f, 0.5f);
  const Eigen::MatrixXf q = Eigen::HouseholderQR<Eigen::MatrixXf>(rnd.matrix(n3, spec.d_id, 1.0f))
                                .householderQ() * Eigen::MatrixXf::Identity(n3, spec.d_id);
  m.idpca_basis = q.transpose();
  m.idpca_scale = rnd.vector(spec.d_id, 0.5f, 2.0f);

  m.matnorm_offset = rnd.vector(spec.d_mat, 1.0f, 10.0f).cast<double>();
  m.matnorm_scale = rnd.vector(spec.d_mat, 0.5f, 2.0f).cast<double>();

  m.corr_mean = rnd.vector(n3, -0.2f, 0.2f);
  m.corr_basis = rnd.matrix(spec.K, n3, 0.1f);
  for (Eigen::Index v = 0; v < V; ++v)
    if (!rnd.chance(spec.corr_support)) {
      m.corr_mean.segment(3 * v, 3).setZero();
      m.corr_basis.middleCols(3 * v, 3).setZero();
    }
  // basis vector k lives on the vertices [start_k, start_k + window) (cyclic)
  const Eigen::Index window = Eigen::Index(spec.corr_window * double(V));
  for (Eigen::Index k = 0; k < spec.K && window < V; ++k) {
    const Eigen::Index start = (k * V) / spec.K;
    for (Eigen::Index v = 0; v < V; ++v)
      if ((v - start + V) % V >= window) m.corr_basis.block(k, 3 * v, 1, 3).setZero();
  }

  m.main = {{52, spec.main_hidden, spec.main_hidden_act}, {spec.main_hidden, spec.K, Activation::identity}};
  const Eigen::Index theta = Eigen::Index(m.theta_size());
  const Eigen::Index z = spec.d_id + spec.d_mat;
  m.hyper.push_back({spec.hyper_hidden_act, rnd.matrix(spec.hyper_hidden, z, 0.5f), rnd.vector(spec.hyper_hidden, -0.1f, 0.1f)});
  m.hyper.push_back({Activation::identity, rnd.matrix(theta, spec.hyper_hidden, 0.3f), rnd.vector(theta, -0.1f, 0.1f)});
  return m;
}

}  // namespace softdeca::infer::testing
