// Skull constraints under the lips (fem/skull_constraints.hpp, step 3 "lip_release", 22 mm by
// default since physics version 5), on the template at level 3 with one layer per tissue: the
// skull-wrap nodes near the lip line and no others become free, bad values are input errors, a model without the lip
// landmarks keeps its wrap, and freeing the drum under the mouth lets the harmonic extension of mouthSmileLeft
// carry more of the rig's skin motion (the clamped drum held the deep lip skin still).
#include <gtest/gtest.h>
#include <petscsys.h>

#include <algorithm>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "fem/activation.hpp"
#include "fem/petsc_session.hpp"
#include "fem/sample_api.hpp"
#include "fem/skull_constraints.hpp"
#include "lhm/pipeline.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

constexpr double kRelease = 22.0;  // mm, the value measured in docs/fem-head.md

const lhm::HeadModel& small_template() { return fixtures::template_model(3, 1); }

/// The drum clamped: lip_release 0 (the default until physics version 5).
SkullConstraintOptions drum_clamped() {
  SkullConstraintOptions o;
  o.lip_release = 0.0;
  return o;
}

Eigen::Vector3d landmark(const lhm::HeadModel& m, const std::string& name) {
  for (const lhm::Landmark& l : m.landmarks)
    if (l.name == name) return m.skin.V.row(l.skin_vertex).transpose();
  ADD_FAILURE() << "no landmark " << name;
  return Eigen::Vector3d::Zero();
}

/// Distance to the lip line mouth_corner_R -> stomion -> mouth_corner_L (written out here again,
/// independently of skull_constraints.cpp).
double lip_distance(const lhm::HeadModel& m, const Eigen::Vector3d& p) {
  const Eigen::Vector3d R = landmark(m, "mouth_corner_R"), L = landmark(m, "mouth_corner_L");
  const Eigen::Vector3d S = 0.5 * (landmark(m, "upper_lip") + landmark(m, "lower_lip"));
  auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (p - (a + t * (b - a))).norm();
  };
  return std::min(segment(R, S), segment(S, L));
}

/// Share of the smile's skin motion that the extension carries through the embedding (B u).
double extension_share(const lhm::HeadModel& m, const SkullConstraints& c) {
  const int smile = lhm::arkit_index("mouthSmileLeft");
  const RowMatX3d& D = m.blendshapes.deltas[smile];
  const RowMatX3d zero = RowMatX3d::Zero(m.tets.mesh.V.rows(), 3);
  const RowMatX3d u = extend_skin_displacements(m, {D}, {zero}, {}, &c)[0];
  RowMatX3d embedded(m.skin.V.rows(), 3);
  for (Eigen::Index s = 0; s < embedded.rows(); ++s) {
    embedded.row(s).setZero();
    for (int k = 0; k < 4; ++k)
      embedded.row(s) += m.embedding.bary(s, k) * (m.tets.mesh.V.row(m.tets.mesh.T(m.embedding.tet[s], k)) +
                                                   u.row(m.tets.mesh.T(m.embedding.tet[s], k)));
  }
  return rig_share(m.skin.V, embedded, m.skin.V + D);
}

}  // namespace

TEST(LipRelease, FreesTheSkullWrapNearTheLipLineAndNothingElse) {
  const lhm::HeadModel& m = small_template();
  SkullConstraintOptions on;
  on.lip_release = kRelease;
  const SkullConstraints clamped = build_skull_constraints(m, drum_clamped());
  const SkullConstraints released = build_skull_constraints(m, on);
  const double r = kRelease;
  EXPECT_EQ(clamped.lip_released_nodes, 0);
  int near = 0, freed = 0;
  for (Eigen::Index n = 0; n < m.tets.mesh.V.rows(); ++n) {
    if (m.tets.node_class[n] == lhm::kFreeNode) {
      EXPECT_EQ(released.node_class[n], lhm::kFreeNode);
      continue;
    }
    const bool is_near = lip_distance(m, m.tets.mesh.V.row(n).transpose()) < r;
    near += is_near;
    EXPECT_NE(clamped.node_class[n], lhm::kFreeNode) << "node " << n;
    EXPECT_EQ(released.node_class[n] == lhm::kFreeNode, is_near) << "node " << n;
    if (released.node_class[n] == lhm::kFreeNode) {
      ++freed;
      EXPECT_EQ(released.jaw_fraction[n], 0.0);
    }
  }
  EXPECT_GT(near, 3);
  EXPECT_EQ(freed, near);
  EXPECT_EQ(released.lip_released_nodes, near);
  EXPECT_EQ(released.to_json()["lip_released_nodes"].get<int>(), near);
  SkullConstraintOptions by_default;
  by_default.lip_release = kDefaultLipRelease;
  EXPECT_EQ(build_skull_constraints(m).lip_released_nodes, build_skull_constraints(m, by_default).lip_released_nodes);
  EXPECT_EQ(kDefaultLipRelease, 18.0);  // physics version 7
}

TEST(LipRelease, BadValuesAreInputErrorsAndNoLandmarksNoRelease) {
  const lhm::HeadModel& m = small_template();
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    SkullConstraintOptions o;
    o.lip_release = bad;
    EXPECT_THROW(build_skull_constraints(m, o, "scene.toml"), InputError) << bad;
  }
  lhm::HeadModel no_lips = m;
  no_lips.landmarks.erase(std::remove_if(no_lips.landmarks.begin(), no_lips.landmarks.end(),
                                         [](const lhm::Landmark& l) { return l.name == "upper_lip"; }),
                          no_lips.landmarks.end());
  SkullConstraintOptions on;
  on.lip_release = kRelease;
  EXPECT_GT(build_skull_constraints(m, on).lip_released_nodes, 0);
  EXPECT_EQ(build_skull_constraints(no_lips, on).lip_released_nodes, 0);
}

TEST(LipRelease, RaisesTheShareOfTheSmileTheExtensionCarries) {
  PetscSession petsc;
  const lhm::HeadModel& m = small_template();
  SkullConstraintOptions on;
  on.lip_release = kRelease;
  const double clamped = extension_share(m, build_skull_constraints(m, drum_clamped()));
  const double released = extension_share(m, build_skull_constraints(m, on));
  std::printf("mouthSmileLeft extension share at L3-K1: clamped drum %.3f, released %.3f\n", clamped, released);
  EXPECT_GT(released, clamped + 0.05);
}

// -softdeca_lip_release MM sets the release of a scene that leaves lip_release unset (the
// candidate default of docs/fem-head.md, "Isochoric targets: volume against the rig"): the same
// nodes as the explicit value, an explicit value wins over it, and a bad value is an input error
// naming the option.
TEST(LipRelease, PetscOptionSetsTheUnsetRelease) {
  PetscSession petsc;
  const lhm::HeadModel& m = small_template();
  SkullConstraintOptions explicit_18;
  explicit_18.lip_release = 18.0;
  const int at_18 = build_skull_constraints(m, explicit_18).lip_released_nodes;
  EXPECT_EQ(default_lip_release(), kDefaultLipRelease);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-softdeca_lip_release", "18"), 0);
  EXPECT_EQ(default_lip_release(), 18.0);
  const SkullConstraints unset = build_skull_constraints(m);
  EXPECT_EQ(unset.lip_released_nodes, at_18);
  EXPECT_EQ(unset.node_class, build_skull_constraints(m, explicit_18).node_class);
  SkullConstraintOptions explicit_22;
  explicit_22.lip_release = kRelease;
  EXPECT_GT(build_skull_constraints(m, explicit_22).lip_released_nodes, at_18);  // the scene's value wins
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-softdeca_lip_release", "-1"), 0);
  try {
    build_skull_constraints(m);
    ADD_FAILURE() << "-softdeca_lip_release -1 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("-softdeca_lip_release"), std::string::npos) << e.what();
  }
  ASSERT_EQ(PetscOptionsClearValue(nullptr, "-softdeca_lip_release"), 0);
  SkullConstraintOptions by_default;
  by_default.lip_release = kDefaultLipRelease;
  EXPECT_EQ(build_skull_constraints(m).lip_released_nodes, build_skull_constraints(m, by_default).lip_released_nodes);
}
