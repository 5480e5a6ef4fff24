#pragma once
// Rigid jaw motion of the mandible nodes (DESIGN.md §4), driven by the four ARKit jaw weights.
//
// Convention (the same as the rig's jaw blendshapes, src/lhm/blendshapes.cpp): for weights
// w = (jawOpen, jawLeft, jawRight, jawForward), the mandible moves rigidly as
//     x' = p + R_Y(yaw) R_a(open) (x - p) + forward * e_Z
// with p = model.jaw_pivot (midpoint of the condyles), a = model.jaw_axis (condyle axis, +X),
//     open    = kJawOpenRadians    * w_jawOpen                      (positive about +a: chin down)
//     yaw     = kJawSideRadians    * (w_jawLeft - w_jawRight)       (positive about +Y: chin to +X,
//                                                                    the subject's left)
//     forward = kJawForwardMm      * w_jawForward                   (mm along +Z, out of the face)
// Cranium nodes never move.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "core/mesh.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// Jaw rotation at jawOpen = 1: 0.35 rad (20 degrees, about 35 mm incisal opening on the template).
inline constexpr double kJawOpenRadians = 0.35;
/// Sideways jaw rotation at jawLeft = 1 or jawRight = 1: 0.12 rad (about 7 degrees).
inline constexpr double kJawSideRadians = 0.12;
/// Protrusion at jawForward = 1 (mm along +Z).
inline constexpr double kJawForwardMm = 6.0;

/// Indices of the jaw weights in lhm::arkit_names().
inline constexpr int kJawForwardIndex = 22, kJawLeftIndex = 23, kJawOpenIndex = 24,
                     kJawRightIndex = 25;

/// A rigid motion x' = R x + t.
struct RigidMotion {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return R * x + t; }
};

/// The mandible's rigid motion for the 52 ARKit weights (only the four jaw weights matter),
/// scaled by `scale` (the load-continuation parameter in [0, 1]).
RigidMotion jaw_motion(const lhm::HeadModel& model, const std::array<double, 52>& weights,
                       double scale = 1.0);

/// Prescribed positions of every constrained node (cranium: rest; mandible: moved by `motion`).
///   rest        #N by 3 node rest positions
///   node_class  #N       lhm::NodeClass
///   returns     #N by 3  positions (free nodes keep their rest position)
RowMatX3d prescribe_skull_nodes(const RowMatX3d& rest, const Eigen::VectorXi& node_class,
                                const RigidMotion& motion);

/// True when any of the four jaw weights is non-zero.
bool has_jaw_motion(const std::array<double, 52>& weights);

}  // namespace softdeca::fem
