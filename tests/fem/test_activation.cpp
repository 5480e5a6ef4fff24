// Activation data: the harmonic extension reproduces linear fields, zero weights give A = I,
// stretches of a known field, and the HDF5 cache round trip with its staleness check.
#include <gtest/gtest.h>
#include <mpi.h>

#include <Eigen/Dense>
#include <filesystem>
#include <random>
#include <unistd.h>

#include <petscsys.h>

#include "core/error.hpp"
#include "fem/activation.hpp"
#include "fem/jaw.hpp"
#include "lhm/head_model.hpp"

using namespace softdeca;
using namespace softdeca::fem;

#include "box_head.hpp"

using softdeca::test::box_model;

TEST(Activation, HarmonicExtensionReproducesLinearFields) {
  // Patch test of the P1 Laplacian: every boundary node prescribed with a linear field, the
  // interior reproduces it to round-off.
  lhm::HeadModel m = box_model(4, 5.0, false);
  const double top = 20.0;
  auto on_boundary = [&](Eigen::Index v) {
    const auto x = m.tets.mesh.V.row(v);
    return x.minCoeff() == 0.0 || x.maxCoeff() == top;
  };
  for (Eigen::Index v = 0; v < m.tets.mesh.V.rows(); ++v)
    m.tets.node_class[v] = on_boundary(v) ? lhm::kCraniumNode : lhm::kFreeNode;
  Eigen::Matrix3d G;
  G << 0.05, 0.02, -0.01, 0.0, -0.03, 0.04, 0.01, 0.0, 0.08;
  const RowMatX3d skin_disp = m.skin.V * G.transpose();
  const RowMatX3d node_disp = m.tets.mesh.V * G.transpose();
  const auto u = extend_skin_displacements(m, {skin_disp}, {node_disp});
  ASSERT_EQ(u.size(), 1u);
  EXPECT_LT((u[0] - node_disp).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Activation, SoftSkinConstraintConvergesWithItsWeight) {
  // Top face free, skin points in the upper tets: the skin term pulls the extension towards the
  // linear field the skin follows; the misfit falls like 1 / skin_weight.
  lhm::HeadModel m = box_model(4, 5.0, false);
  for (Eigen::Index v = 0; v < m.tets.mesh.V.rows(); ++v) {
    const auto x = m.tets.mesh.V.row(v);
    const bool side = x(0) == 0.0 || x(0) == 20.0 || x(1) == 0.0 || x(1) == 20.0 || x(2) == 0.0;
    m.tets.node_class[v] = side ? lhm::kCraniumNode : lhm::kFreeNode;
  }
  Eigen::Matrix3d G;
  G << 0.05, 0.02, -0.01, 0.0, -0.03, 0.04, 0.01, 0.0, 0.08;
  const RowMatX3d skin_disp = m.skin.V * G.transpose();
  const RowMatX3d node_disp = m.tets.mesh.V * G.transpose();
  double err[2];
  const double weights[2] = {1e2, 1e4};
  for (int k = 0; k < 2; ++k) {
    ActivationOptions o;
    o.skin_weight = weights[k];
    err[k] = (extend_skin_displacements(m, {skin_disp}, {node_disp}, o)[0] - node_disp).cwiseAbs().maxCoeff();
  }
  EXPECT_LT(err[1], 0.05 * err[0]);
  EXPECT_LT(err[1], 1e-3 * node_disp.cwiseAbs().maxCoeff());
}

TEST(Activation, ZeroWeightsGiveIdentityAndStretchesMatchTheField) {
  lhm::HeadModel m = box_model(3, 4.0, true);
  // One shape (index 43: mouthSmileLeft) moves the skin by a linear field; with the skull fixed
  // the extension is not linear, but its F must be non-trivial.
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G(0, 0) = 0.1;
  m.blendshapes.deltas[43] = m.skin.V * G.transpose();
  const ActivationData d = compute_activation(m);
  ASSERT_EQ(d.targeted_tets.size(), m.tets.mesh.T.rows());
  std::array<double, 52> zero{};
  for (Eigen::Index e = 0; e < d.targeted_tets.size(); ++e)
    EXPECT_EQ((d.blend(e, zero) - Eigen::Matrix3d::Identity()).norm(), 0.0);
  // Shapes with zero skin deltas and no jaw motion have log S = 0 exactly.
  EXPECT_EQ(d.log_stretch[0].norm(), 0.0);
  EXPECT_GT(d.log_stretch[43].norm(), 1e-3);
  // jawOpen moves the mandible half of the skull layer: non-zero stretch.
  EXPECT_GT(d.log_stretch[kJawOpenIndex].norm(), 1e-3);
  // Blending is exp of the weighted log: weight 2 squares the activation.
  std::array<double, 52> w1{}, w2{};
  w1[43] = 1.0;
  w2[43] = 2.0;
  const Eigen::Matrix3d A1 = d.blend(5, w1), A2 = d.blend(5, w2);
  EXPECT_LT((A1 * A1 - A2).norm(), 1e-12);
  EXPECT_LT((A1 - A1.transpose()).norm(), 1e-14);
  EXPECT_GT(A1.determinant(), 0.0);
}

TEST(Activation, CacheRoundTripAndStaleness) {
  lhm::HeadModel m = box_model(2, 4.0, false);
  m.blendshapes.deltas[10] = RowMatX3d::Constant(m.skin.V.rows(), 3, 0.3);
  const auto dir = std::filesystem::temp_directory_path() / ("softdeca_act_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "activation.h5";
  const ActivationData a = load_or_compute_activation(m, file);
  EXPECT_FALSE(a.from_cache);
  ASSERT_TRUE(std::filesystem::exists(file));
  const ActivationData b = load_or_compute_activation(m, file);
  EXPECT_TRUE(b.from_cache);
  for (int i = 0; i < 52; ++i) EXPECT_EQ((a.log_stretch[i] - b.log_stretch[i]).norm(), 0.0);
  EXPECT_EQ(a.targeted_tets, b.targeted_tets);
  // A changed model is stale: recomputed.
  m.blendshapes.deltas[10](0, 0) += 1.0;
  EXPECT_FALSE(load_activation(file, activation_model_hash(m, build_skull_constraints(m))).has_value());
  const ActivationData c = load_or_compute_activation(m, file);
  EXPECT_FALSE(c.from_cache);
  std::filesystem::remove_all(dir);
}

TEST(Activation, JawShapesTakeTheirOwnSkinWeight) {
  // The four jaw shapes are extended with jaw_skin_weight, the other 48 with skin_weight: each
  // group equals a run with that weight for every shape.
  lhm::HeadModel m = box_model(3, 4.0, true);
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G(0, 0) = 0.1;
  m.blendshapes.deltas[43] = m.skin.V * G.transpose();
  m.blendshapes.deltas[kJawOpenIndex] = m.skin.V * G.transpose();
  ActivationOptions split, low, high;
  split.skin_weight = low.skin_weight = low.jaw_skin_weight = 3.0;
  split.jaw_skin_weight = high.skin_weight = high.jaw_skin_weight = 100.0;
  const ActivationData s = compute_activation(m, split), l = compute_activation(m, low), h = compute_activation(m, high);
  EXPECT_LT(((*s.node_extension)[43] - (*l.node_extension)[43]).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT(((*s.node_extension)[kJawOpenIndex] - (*h.node_extension)[kJawOpenIndex]).cwiseAbs().maxCoeff(), 1e-10);
  // and the two weights do give different extensions of the smile
  EXPECT_GT(((*l.node_extension)[43] - (*h.node_extension)[43]).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Activation, SkinWeightOptionsEnterTheCacheKey) {
  // -softdeca_activation_skin_weight changes the extension and the key (a cache of the default weights is
  // stale for it); without the option the key is the defaults' again. A bad value is an input error.
  lhm::HeadModel m = box_model(2, 4.0, false);
  m.blendshapes.deltas[10] = RowMatX3d::Constant(m.skin.V.rows(), 3, 0.3);
  const SkullConstraints skull = build_skull_constraints(m);
  const std::string plain = activation_model_hash(m, skull);
  const auto dir = std::filesystem::temp_directory_path() / ("softdeca_act_sw_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "activation.h5";
  const ActivationData a = load_or_compute_activation(m, file);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-softdeca_activation_skin_weight", "0.5"), 0);
  EXPECT_NE(activation_model_hash(m, skull), plain);
  EXPECT_EQ(activation_options_from_petsc().skin_weight, 0.5);
  const ActivationData b = load_or_compute_activation(m, file);
  EXPECT_FALSE(b.from_cache);
  EXPECT_GT(((*a.node_extension)[10] - (*b.node_extension)[10]).cwiseAbs().maxCoeff(), 1e-4);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-softdeca_activation_skin_weight", "-1"), 0);
  EXPECT_THROW(activation_options_from_petsc(), InputError);
  ASSERT_EQ(PetscOptionsClearValue(nullptr, "-softdeca_activation_skin_weight"), 0);
  EXPECT_EQ(activation_model_hash(m, skull), plain);
  std::filesystem::remove_all(dir);
}
