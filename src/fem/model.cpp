// Model helpers: lumped gravity, dead-load tractions, tet orientation, the materials without
// the inversion barrier.
#include "fem/model.hpp"

#include <cmath>

#include "core/error.hpp"
#include "fem/materials/registry.hpp"

namespace softdeca::fem {

bool has_inversion_barrier(const ElasticModel& model) {
  for (const MaterialPtr& m : model.materials)
    if (without_inversion_barrier(m) != m) return true;
  return false;
}

WithoutInversionBarrier::WithoutInversionBarrier(ElasticModel& model) : model_(model) {
  if (!has_inversion_barrier(model)) return;
  with_barrier_ = model.materials;
  for (MaterialPtr& m : model.materials) m = without_inversion_barrier(m);
}

WithoutInversionBarrier::~WithoutInversionBarrier() {
  if (!with_barrier_.empty()) model_.materials = std::move(with_barrier_);
}

Eigen::VectorXd gravity_forces(const ElasticModel& model, const Eigen::Vector3d& g) {
  const TetMesh& m = model.mesh;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * m.num_nodes());
  for (int t = 0; t < m.num_tets(); ++t) {
    const double V = tet_signed_volume(m.V.row(m.T(t, 0)), m.V.row(m.T(t, 1)), m.V.row(m.T(t, 2)),
                                       m.V.row(m.T(t, 3)));
    const double rho = model.materials[model.tet_material[t]]->density();
    for (int a = 0; a < 4; ++a) f.segment<3>(3 * m.T(t, a)) += 0.25 * rho * V * g;
  }
  return f;
}

Eigen::VectorXd traction_forces(const TetMesh& mesh, const RowMatX3i& faces, const Eigen::Vector3d& t) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * mesh.num_nodes());
  for (int i = 0; i < faces.rows(); ++i) {
    const Eigen::Vector3d a = mesh.V.row(faces(i, 0)), b = mesh.V.row(faces(i, 1)), c = mesh.V.row(faces(i, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    for (int k = 0; k < 3; ++k) f.segment<3>(3 * faces(i, k)) += area / 3.0 * t;
  }
  return f;
}

void orient_tets(TetMesh& mesh, const std::string& source, double tol) {
  const int n = mesh.num_tets();
  if (n == 0) throw InputError(source, "tets", "mesh has no tetrahedra");
  std::vector<double> vol(n);
  double mean = 0.0;
  for (int t = 0; t < n; ++t) {
    vol[t] = tet_signed_volume(mesh.V.row(mesh.T(t, 0)), mesh.V.row(mesh.T(t, 1)), mesh.V.row(mesh.T(t, 2)),
                               mesh.V.row(mesh.T(t, 3)));
    mean += std::abs(vol[t]) / n;
  }
  for (int t = 0; t < n; ++t) {
    if (!(std::abs(vol[t]) > tol * mean))
      throw InputError(source, "tets", "tetrahedron " + std::to_string(t) + " is degenerate (volume " +
                                           std::to_string(vol[t]) + " mm^3; expected > 0)");
    if (vol[t] < 0) std::swap(mesh.T(t, 2), mesh.T(t, 3));
  }
}

}  // namespace softdeca::fem
