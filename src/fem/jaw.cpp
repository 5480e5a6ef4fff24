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

// x' = p + R_Y(yaw) R_a(open) (x - p) + f e_Z   =>   R = R_Y R_a,  t = p - R p + f e_Z
RigidMotion jaw_motion(const lhm::HeadModel& model, const std::array<double, 52>& w, double scale) {
  const auto& j = jaw_indices();
  const double open = scale * kJawOpenRadians * w[j.open];
  const double yaw = scale * kJawSideRadians * (w[j.left] - w[j.right]);
  const double forward = scale * kJawForwardMm * w[j.forward];
  const Eigen::Vector3d axis = model.jaw_axis.normalized();
  RigidMotion m;
  m.R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(open, axis))
            .toRotationMatrix();
  m.t = model.jaw_pivot - m.R * model.jaw_pivot + forward * Eigen::Vector3d::UnitZ();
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
