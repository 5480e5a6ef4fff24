#pragma once
// Surface registration of one skin onto another of a different topology (softdeca import):
// a similarity from a few landmarks, an RBF warp on the landmarks, then non-rigid closest-point
// iterations with a membrane smoothness term (see registration.cpp for the energy).
#include <string>
#include <utility>
#include <vector>

#include "core/mesh.hpp"
#include "core/summary.hpp"

namespace softdeca::lhm {

/// A correspondence: vertex `source` of the moving surface belongs at vertex `target` of the fixed one.
struct VertexPair {
  std::string name;
  int source = -1, target = -1;
};

struct RegistrationOptions {
  int iterations = 12;               ///< closest-point iterations
  double stiffness_start = 40.0;     ///< membrane weight lambda of the first iteration
  double stiffness_end = 2.0;        ///< ... and of the last (geometric schedule)
  double landmark_weight = 10.0;     ///< weight of a landmark pair against one closest-point pair
  double max_distance_mm = 25.0;     ///< closest points farther than this are not used
  double min_normal_dot = 0.5;       ///< closest points whose face normal disagrees more are not used
};

/// Umeyama similarity (rotation, uniform scale, translation) taking points A (#P by 3) to B:
/// minimises sum |s R a_i + t - b_i|^2. With fewer than 3 points, no rotation: scale from the
/// spread about the centroids, translation of the centroids. Returns the 4 by 4 transform.
Eigen::Matrix4d similarity_from_points(const RowMatX3d& A, const RowMatX3d& B);

/// Registers `source` (any closed or open triangle surface) onto `target`:
///   1. similarity: `initial` (4 by 4) when given, else similarity_from_points on the landmark
///      pairs' positions,
///   2. RBF warp on the landmark pairs when there are at least 4 (not coplanar),
///   3. `iterations` of non-rigid closest-point registration (registration.cpp).
/// Returns the registered source vertices (#source.V by 3). `report` receives the
/// iterations' mean/max distances and the final figures.
RowMatX3d register_surface(const TriMesh& source, const TriMesh& target, const std::vector<VertexPair>& landmarks,
                           const RegistrationOptions& options, const Eigen::Matrix4d* initial = nullptr,
                           Json* report = nullptr);

}  // namespace softdeca::lhm
