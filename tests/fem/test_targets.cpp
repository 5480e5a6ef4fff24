// Shape targets (docs/fem-head.md, "Shape targeting"): every stored target stretch lies in the
// tissue-plausible range [0.5, 2], a (tet, shape) pair whose extension inverts takes its
// neighbours' log-stretch instead of the rest shape, and isochoric targets (det A = 1) change
// the tissue's volume less than the volumetric extension's own targets.
#include <gtest/gtest.h>
#include <mpi.h>
#include <petscsys.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;

#include "box_head.hpp"
#include "sphere_head.hpp"

namespace {

Eigen::Matrix3d unpack(const Eigen::Matrix<double, 1, 6>& v) {
  Eigen::Matrix3d M;
  M << v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2];
  return M;
}

double soft_tissue_volume(const lhm::HeadModel& m, const RowMatX3d& X) {
  const auto& T = m.tets.mesh.T;
  double v = 0.0;
  for (Eigen::Index e = 0; e < T.rows(); ++e)
    v += tet_signed_volume(X.row(T(e, 0)), X.row(T(e, 1)), X.row(T(e, 2)), X.row(T(e, 3)));
  return v;
}

}  // namespace

TEST(Targets, StretchesStayInTheRangeAndInvertedPairsAreFilled) {
  lhm::HeadModel m = test::box_model(4, 5.0, false);
  // Shape 10 stretches the skin threefold along z (beyond max_stretch 2); shape 11 drags one
  // skin point 40 mm through the box, which inverts the extension around it.
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G(2, 2) = 2.0;
  m.blendshapes.deltas[10] = m.skin.V * G.transpose();
  m.blendshapes.deltas[11] = RowMatX3d::Zero(m.skin.V.rows(), 3);
  m.blendshapes.deltas[11](0, 2) = -40.0;
  const ActivationOptions range;
  const ActivationData d = compute_activation(m, range);
  EXPECT_GT(d.clamped_stretches, 0);
  ASSERT_GT(d.inverted_tets, 0) << "the dragged point no longer inverts the extension: the test needs a harder shape";
  EXPECT_EQ(d.filled_pairs, d.inverted_tets);  // every tet of the box is reachable from a valid one
  const double lo = std::log(range.min_stretch), hi = std::log(range.max_stretch);
  for (int i : {10, 11})
    for (Eigen::Index e = 0; e < d.log_stretch[i].rows(); ++e) {
      const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(unpack(d.log_stretch[i].row(e))).eigenvalues();
      EXPECT_GE(ev.minCoeff(), lo - 1e-12) << "shape " << i << " tet " << e;
      EXPECT_LE(ev.maxCoeff(), hi + 1e-12) << "shape " << i << " tet " << e;
    }
  // The filled pairs are no holes: no tet of the dragged shape is left at the rest shape.
  int at_rest = 0;
  for (Eigen::Index e = 0; e < d.log_stretch[11].rows(); ++e) at_rest += d.log_stretch[11].row(e).isZero(0.0);
  EXPECT_EQ(at_rest, 0);
}

TEST(Targets, IsochoricTargetsChangeTheVolumeLess) {
  PetscSession petsc;
  const lhm::HeadModel m = test::sphere_head(2, 1);
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const auto w = lhm::parse_weights("mouthSmileLeft=1, jawOpen=0.3", "test");
  const double rest = soft_tissue_volume(m, m.tets.mesh.V), rest_fat = s.fat_volume(m.tets.mesh.V);
  double dv[2], dv_fat[2];
  for (int iso = 0; iso < 2; ++iso) {
    HeadMaterials mat;
    mat.isochoric_muscle = mat.isochoric_fat = iso == 1;
    const SampleResult r = s.solve(mat, w);
    ASSERT_TRUE(r.stats.valid) << r.stats.snes_reason;
    const RowMatX3d X = s.node_positions();
    dv[iso] = soft_tissue_volume(m, X) / rest - 1.0;
    dv_fat[iso] = s.fat_volume(X) / rest_fat - 1.0;
  }
  std::printf("soft-tissue volume change: volumetric targets %.4f %%, isochoric %.4f %%; fat %.4f %% vs %.4f %%\n",
              100 * dv[0], 100 * dv[1], 100 * dv_fat[0], 100 * dv_fat[1]);
  EXPECT_LT(std::abs(dv[1]), std::abs(dv[0]));
  EXPECT_LT(std::abs(dv_fat[1]), std::abs(dv_fat[0]));
}

// Isochoric targets drop the extension's volume change tr(L): "deviatoric" takes a third from
// every direction, so a tet the extension stretches along the layers gets only a third of that
// stretch; "thickness" takes it all from the direction through the layers and keeps the stretch
// along them. On the sphere head's smile the thickness projection keeps volume as the deviatoric
// one does (det A = 1 either way) and the FEM skin follows the rig more closely.
TEST(Targets, ThicknessProjectionKeepsTheStretchAlongTheLayers) {
  PetscSession petsc;
  const lhm::HeadModel m = test::sphere_head(2, 1);
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  s.set_skin_detail(false);
  const auto w = lhm::parse_weights("mouthSmileLeft=1", "test");
  const double rest = soft_tissue_volume(m, m.tets.mesh.V);
  double share[3], dv[3];
  for (int k = 0; k < 3; ++k) {  // volumetric, deviatoric, thickness
    HeadMaterials mat;
    mat.isochoric_muscle = mat.isochoric_fat = k > 0;
    mat.isochoric_projection = k == 2 ? "thickness" : "deviatoric";
    const SampleResult r = s.solve(mat, w);
    ASSERT_TRUE(r.stats.valid) << r.stats.snes_reason;
    share[k] = rig_share(m.skin.V, r.embedded, r.linear);
    dv[k] = soft_tissue_volume(m, s.node_positions()) / rest - 1.0;
  }
  std::printf("rig share volumetric %.4f, deviatoric %.4f, thickness %.4f; volume change %.4f / %.4f / %.4f %%\n",
              share[0], share[1], share[2], 100 * dv[0], 100 * dv[1], 100 * dv[2]);
  EXPECT_GT(share[2], share[1]);
  EXPECT_LT(std::abs(dv[2]), std::abs(dv[0]));
  HeadMaterials bad;
  bad.isochoric_projection = "radial";
  EXPECT_THROW(s.solve(bad, w), InputError);
}

// The "extension" blend (effects/muscles.cpp, the default) targets the stretch of the blended
// extension sum_i w_i u_i, bounded per tet by its strongest weighted shape: a shape given twice
// (two slots with the same skin motion, both at 1) targets about what the shape alone does, where
// the sum of log-stretches ("sum", before) doubles it. A single shape at weight 1 keeps its target
// to rounding (the extension's log-stretch comes from one eigen-solve of the blended F^T F, the
// sum's from the cached log S_i); a bad option value is an InputError naming it.
TEST(Targets, ExtensionBlendIsBoundedByTheStrongestShape) {
  PetscSession petsc;
  lhm::HeadModel m = test::sphere_head(2, 1);
  const auto single = lhm::parse_weights("mouthSmileLeft=1", "test");
  auto twice = lhm::parse_weights("mouthSmileLeft=1, cheekPuff=1", "test");
  const auto puff = lhm::parse_weights("cheekPuff=1", "test");
  for (int i = 0; i < 52; ++i)
    if (puff[i] != 0.0)
      for (int j = 0; j < 52; ++j)
        if (single[j] != 0.0) m.blendshapes.deltas[i] = m.blendshapes.deltas[j];
  RowMatX3d x[2][2];  // [sum, extension][single, twice]
  for (int k = 0; k < 2; ++k) {
    if (k == 0) PetscOptionsSetValue(nullptr, "-softdeca_target_blend", "sum");
    HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
    PetscOptionsClearValue(nullptr, "-softdeca_target_blend");
    for (int c = 0; c < 2; ++c) {
      const SampleResult r = s.solve(HeadMaterials{}, c == 0 ? single : twice);
      ASSERT_TRUE(r.stats.valid) << r.stats.snes_reason;
      x[k][c] = s.node_positions();
    }
  }
  const double sum_gap = (x[0][1] - x[0][0]).norm(), extension_gap = (x[1][1] - x[1][0]).norm();
  std::printf("|x(twice) - x(single)|: sum %.4f mm, extension %.4f mm\n", sum_gap, extension_gap);
  EXPECT_LT((x[1][0] - x[0][0]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(sum_gap, 0.0);
  EXPECT_LT(extension_gap, 0.2 * sum_gap);
  PetscOptionsSetValue(nullptr, "-softdeca_target_blend", "mean");
  EXPECT_THROW(HeadSolver(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF), InputError);
  PetscOptionsClearValue(nullptr, "-softdeca_target_blend");
}

// -softdeca_target_inside_skin 1 (effects/muscles.cpp): the targets of tets outside the rest skin
// are scaled by their inside share; the default targets every tet whole. The report counts the
// tets partly outside the skin as tet_shares_inside does, and the solution moves only if there are any.
TEST(Targets, InsideSkinOptionScalesTheTargetsOfTetsOutsideTheSkin) {
  PetscSession petsc;
  const lhm::HeadModel m = test::sphere_head(2, 1);
  const auto w = lhm::parse_weights("mouthSmileLeft=1", "test");
  HeadSolver plain(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  PetscOptionsSetValue(nullptr, "-softdeca_target_inside_skin", "1");
  HeadSolver inside(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  PetscOptionsClearValue(nullptr, "-softdeca_target_inside_skin");
  ASSERT_TRUE(plain.solve(HeadMaterials{}, w).stats.valid);
  const RowMatX3d x0 = plain.node_positions();
  ASSERT_TRUE(inside.solve(HeadMaterials{}, w).stats.valid);
  const RowMatX3d x1 = inside.node_positions();
  const std::vector<double> share = tet_shares_inside(m.tets.mesh, m.skin);
  const long long outside = std::count_if(share.begin(), share.end(), [](double c) { return c < 1.0; });
  EXPECT_EQ(plain.report()["muscles"]["target_inside_skin"].get<bool>(), false);
  EXPECT_EQ(inside.report()["muscles"]["target_inside_skin"].get<bool>(), true);
  EXPECT_EQ(inside.report()["muscles"]["outside_skin_tets"].get<long long>(), outside);
  std::printf("tets partly outside the skin: %lld of %zu, |x(inside) - x(default)| %.4f mm\n", outside, share.size(),
              (x1 - x0).norm());
  if (outside > 0) EXPECT_GT((x1 - x0).cwiseAbs().maxCoeff(), 0.0);
  else EXPECT_EQ((x1 - x0).cwiseAbs().maxCoeff(), 0.0);
}
