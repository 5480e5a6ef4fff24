// HeadSolver on a box stand-in head: effect names, rest state, muscle-driven motion toward the
// linear rig, rig_share, rigid jaw and the jaw convention. (The activation cache is tested in
// test_activation.cpp.)
#include <gtest/gtest.h>
#include <mpi.h>

#include "box_head.hpp"
#include "core/error.hpp"
#include "fem/head_solver.hpp"
#include "fem/jaw.hpp"
#include "fem/petsc_session.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

/// Box head: lower half muscle layer (muscle id 0), upper half fat; skin in the upper half;
/// mouthSmileLeft (43) shears the skin along +X in proportion to height.
lhm::HeadModel smile_box() {
  lhm::HeadModel m = test::box_model(4, 5.0, true);
  const auto& V = m.tets.mesh.V;
  const auto& T = m.tets.mesh.T;
  for (Eigen::Index e = 0; e < T.rows(); ++e) {
    const double zc = 0.25 * (V(T(e, 0), 2) + V(T(e, 1), 2) + V(T(e, 2), 2) + V(T(e, 3), 2));
    const bool muscle = zc < 10.0;
    m.tets.region[e] = muscle ? lhm::kMuscleLayer : lhm::kFat;
    m.tets.muscle[e] = muscle ? 0 : -1;
  }
  for (Eigen::Index s = 0; s < m.skin.V.rows(); ++s) m.blendshapes.deltas[43].row(s) << 0.1 * m.skin.V(s, 2), 0, 0;
  return m;
}

double mean_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().mean(); }

}  // namespace

TEST(HeadSolver, UnknownEffectIsInputErrorListingKnownOnes) {
  PetscSession petsc;
  const lhm::HeadModel m = smile_box();
  try {
    HeadSolver s(m, {"elasticity", "gravityy"}, MPI_COMM_SELF, "scene.toml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gravityy"), std::string::npos);
    EXPECT_NE(what.find("muscles"), std::string::npos);
    EXPECT_NE(what.find("jaw"), std::string::npos);
  }
  EXPECT_THROW(HeadSolver(m, {"muscles"}, MPI_COMM_SELF), InputError);  // elasticity missing
}

TEST(HeadSolver, RestStateHasZeroResidualAndDisplacement) {
  PetscSession petsc;
  const lhm::HeadModel m = smile_box();
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const std::array<double, 52> zero{};
  const SampleResult r = s.solve(HeadMaterials{}, zero);
  EXPECT_TRUE(r.stats.converged);
  EXPECT_LT(r.stats.residual_norm, 1e-12);
  EXPECT_EQ((r.skin - m.skin.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((s.node_positions() - m.tets.mesh.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(r.stats.min_det_F, 1.0, 1e-12);
}

TEST(HeadSolver, MusclesMoveTheSkinTowardTheLinearRig) {
  PetscSession petsc;
  const lhm::HeadModel m = smile_box();
  HeadSolver s(m, {"elasticity", "muscles"}, MPI_COMM_SELF);
  std::array<double, 52> w{};
  w[43] = 1.0;
  // Default (fat_targeting = 1): the whole tissue targets the shape, the skin follows the rig.
  HeadMaterials mat;
  const SampleResult full = s.solve(mat, w);
  ASSERT_TRUE(full.stats.converged) << full.stats.snes_reason;
  EXPECT_GT(full.stats.min_det_F, 0.0);
  EXPECT_TRUE(full.skin.allFinite());
  const double rest_to_linear = mean_distance(m.skin.V, full.linear);
  EXPECT_GT(rest_to_linear, 0.3);
  EXPECT_LT(mean_distance(full.skin, full.linear), 0.2 * rest_to_linear);
  // The skin moved along +X (the smile direction), not elsewhere.
  EXPECT_GT((full.skin - m.skin.V).col(0).mean(), 0.1);

  // Passive fat (fat_targeting = 0): the muscle layer alone drags it; stronger muscles reach
  // further, and a half-targeted fat lies between.
  mat.fat_targeting = 0.0;
  mat.muscle_strength = 4.0;
  const SampleResult strong = s.solve(mat, w);
  ASSERT_TRUE(strong.stats.converged) << strong.stats.snes_reason;
  const double strong_to_linear = mean_distance(strong.skin, full.linear);
  EXPECT_LT(strong_to_linear, 0.8 * rest_to_linear);
  mat.muscle_strength = 1.0;
  const SampleResult weak = s.solve(mat, w);
  ASSERT_TRUE(weak.stats.converged);
  EXPECT_GT(mean_distance(weak.skin, full.linear), strong_to_linear);
  mat.fat_targeting = 0.5;
  const SampleResult half = s.solve(mat, w);
  ASSERT_TRUE(half.stats.converged);
  EXPECT_LT(mean_distance(half.skin, full.linear), mean_distance(weak.skin, full.linear));
  EXPECT_GT(mean_distance(half.skin, full.linear), mean_distance(full.skin, full.linear));
  // Out of range: an input error naming the field.
  mat.fat_targeting = 1.5;
  EXPECT_THROW(s.solve(mat, w), InputError);
}

TEST(RigShare, HalfFullAndNone) {
  RowMatX3d rest = RowMatX3d::Random(50, 3), d = RowMatX3d::Random(50, 3);
  EXPECT_NEAR(rig_share(rest, rest + 0.5 * d, rest + d), 0.5, 1e-12);
  EXPECT_NEAR(rig_share(rest, rest + d, rest + d), 1.0, 1e-12);
  EXPECT_EQ(rig_share(rest, rest + d, rest), 0.0);  // the rig does not move
  // Motion across the rig's offsets does not count.
  RowMatX3d across = RowMatX3d::Zero(50, 3);
  for (int v = 0; v < 50; ++v) across.row(v) = d.row(v).cross(Eigen::RowVector3d(0.3, -0.2, 0.9));
  EXPECT_NEAR(rig_share(rest, rest + across, rest + d), 0.0, 1e-12);
}

TEST(HeadSolver, JawNodesFollowTheRigidMotion) {
  PetscSession petsc;
  const lhm::HeadModel m = smile_box();
  HeadSolver s(m, {"elasticity", "jaw"}, MPI_COMM_SELF);
  std::array<double, 52> w{};
  w[kJawOpenIndex] = 0.3;
  const SampleResult r = s.solve(HeadMaterials{}, w);
  ASSERT_TRUE(r.stats.converged) << r.stats.snes_reason;
  EXPECT_GT(r.stats.min_det_F, 0.0);
  const RigidMotion motion = jaw_motion(m, w);
  const RowMatX3d X = s.node_positions();
  int moved = 0;
  for (Eigen::Index n = 0; n < X.rows(); ++n) {
    const Eigen::Vector3d rest = m.tets.mesh.V.row(n).transpose();
    if (m.tets.node_class[n] == lhm::kMandibleNode) {
      EXPECT_LT((X.row(n).transpose() - motion.apply(rest)).norm(), 1e-9);
      ++moved;
    } else if (m.tets.node_class[n] == lhm::kCraniumNode) {
      EXPECT_EQ((X.row(n).transpose() - rest).norm(), 0.0);
    }
  }
  EXPECT_GT(moved, 0);
  EXPECT_GT((motion.apply(Eigen::Vector3d(10, 0, 0)) - Eigen::Vector3d(10, 0, 0)).norm(), 0.3);
}

TEST(Jaw, IndicesAndConventionMatchTheRig) {
  EXPECT_EQ(lhm::arkit_index("jawOpen"), kJawOpenIndex);
  EXPECT_EQ(lhm::arkit_index("jawLeft"), kJawLeftIndex);
  EXPECT_EQ(lhm::arkit_index("jawRight"), kJawRightIndex);
  EXPECT_EQ(lhm::arkit_index("jawForward"), kJawForwardIndex);
  lhm::HeadModel m;
  m.jaw_pivot = Eigen::Vector3d(0, 0, -80);
  m.jaw_axis = Eigen::Vector3d::UnitX();
  std::array<double, 52> w{};
  w[kJawOpenIndex] = 1.0;
  // The chin (in front of and below the pivot) moves down by the documented angle.
  const Eigen::Vector3d chin(0, -60, 10);
  const RigidMotion open = jaw_motion(m, w);
  const Eigen::Vector3d a = chin - m.jaw_pivot, b = open.apply(chin) - m.jaw_pivot;
  EXPECT_LT(open.apply(chin).y(), chin.y());
  EXPECT_NEAR(std::acos(a.dot(b) / (a.norm() * b.norm())), kJawOpenRadians, 1e-12);
  // Half the weight, half the angle (the continuation ramps linearly in angle).
  const RigidMotion half = jaw_motion(m, w, 0.5);
  const Eigen::Vector3d c = half.apply(chin) - m.jaw_pivot;
  EXPECT_NEAR(std::acos(a.dot(c) / (a.norm() * c.norm())), 0.5 * kJawOpenRadians, 1e-12);
  // jawLeft moves the chin to +X.
  std::array<double, 52> left{};
  left[kJawLeftIndex] = 1.0;
  EXPECT_GT(jaw_motion(m, left).apply(chin).x(), 0.0);
}
