#include "fem/jaw.hpp"

#include <cmath>


namespace softdeca::fem {
namespace {
struct JawIndices {
  int open, left, right, forward;
};
// Positions in lhm::arkit_names() (Apple's order); test_jaw checks them against arkit_index.
const JawIndices& jaw_indices() {
  static const JawIndices idx{kJawOpenIndex, kJawLeftIndex, kJawRightIndex, kJawForwardIndex};
  return idx;
}
}  // namespace

bool has_jaw_motion(const std::array<double, 52>& w) {
  const auto& j = jaw_indices();
  return w[j.open] != 0.0 || w[j.left] != 0.0 || w[j.right] != 0.0 || w[j.forward] != 0.0;
}

RigidMotion jaw_motion(const lhm::HeadModel& model, const std::array<double, 52>& w, double scale) {
  std::array<double, 52> scaled = w;
  for (double& x : scaled) x *= scale;
  const Eigen::Isometry3d T = lhm::mandible_transform(model, scaled);
  RigidMotion m;
  m.R = T.linear();
  m.t = T.translation();
  return m;
}

RowMatX3d prescribe_skull_nodes(const RowMatX3d& rest, const Eigen::VectorXi& node_class,
                                const RigidMotion& motion) {
  RowMatX3d x = rest;
  for (Eigen::Index i = 0; i < rest.rows(); ++i)
    if (node_class[i] == lhm::kMandibleNode)
      x.row(i) = motion.apply(rest.row(i).transpose()).transpose();
  return x;
}

}  // namespace softdeca::fem
