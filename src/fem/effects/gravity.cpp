// Effect "gravity": the body force of a CHANGE of gravity. The captured neutral (the template,
// a scanned face) already hangs under the reference gravity g_ref = 1 g along -Y (upright head),
// so the rest state is its equilibrium; the effect adds only the difference:
//     E_grav(u) = - f . u,   f_a = sum_{e ∋ a} rho_e V_e (g - g_ref) / 4     (lumped, per node a)
// ramped with the load parameter s (f -> s f). rho_e is the density of the tet's region
// (materials.fat / materials.muscle, kg/m^3 -> t/mm^3), V_e its rest volume, g in mm/s^2 (N = t
// mm/s^2). Lying on the back is g = 1 g along -Z (the face looks up, +Z): the change (0, +g, -g)
// pulls the soft tissue back and toward the crown; upside down (+Y) doubles the reference along
// +Y; g = g_ref adds nothing. A potential linear in u: gradient -f, Hessian 0.
#include "fem/effects/effect.hpp"

#include <cmath>

#include "core/error.hpp"
#include "fem/units.hpp"

namespace softdeca::fem {

Eigen::Vector3d reference_gravity() { return {0.0, -units::kStandardGravity, 0.0}; }

namespace {

const Eigen::Vector3d kReferenceGravity = reference_gravity();

class Gravity : public HeadEffect {
 public:
  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const auto& a = s.materials.gravity.acceleration;
    g_ = Eigen::Vector3d(a[0], a[1], a[2]);
    if (!g_.allFinite()) throw InputError("materials", "gravity.acceleration", "expected 3 finite numbers (mm/s^2)");
    const double rho_fat = units::tonne_per_mm3_from_kg_per_m3(s.materials.fat.density);
    const double rho_muscle = units::tonne_per_mm3_from_kg_per_m3(s.materials.muscle.density);
    const TetMesh& m = p.model.mesh;
    const Eigen::Vector3d dg = g_ - kReferenceGravity;
    force_ = Eigen::VectorXd::Zero(3 * m.num_nodes());
    mass_ = 0.0;
    for (int e = 0; e < m.num_tets(); ++e) {
      const double rho = p.head.tets.region[e] == lhm::kFat ? rho_fat : rho_muscle;
      const double V = tet_signed_volume(m.V.row(m.T(e, 0)), m.V.row(m.T(e, 1)), m.V.row(m.T(e, 2)), m.V.row(m.T(e, 3)));
      mass_ += rho * V;
      for (int k = 0; k < 4; ++k) force_.segment<3>(3 * m.T(e, k)) += 0.25 * rho * V * dg;
    }
  }
  // external_force is reset to 0 before every load step once it has the model's size.
  void apply(double s, HeadProblem& p) override {
    if (p.model.external_force.size() != force_.size()) p.model.external_force = Eigen::VectorXd::Zero(force_.size());
    p.model.external_force += s * force_;
  }
  Json report() const override {
    const Eigen::Vector3d dg = g_ - kReferenceGravity;
    return {{"acceleration_mm_s2", {g_.x(), g_.y(), g_.z()}},
            {"reference_mm_s2", {kReferenceGravity.x(), kReferenceGravity.y(), kReferenceGravity.z()}},
            {"change_mm_s2", {dg.x(), dg.y(), dg.z()}},
            {"soft_tissue_mass_kg", mass_ * 1e3},
            {"total_force_N", mass_ * dg.norm()}};
  }

 private:
  Eigen::Vector3d g_ = kReferenceGravity;
  Eigen::VectorXd force_;
  double mass_ = 0.0;  // t
};

}  // namespace

std::unique_ptr<HeadEffect> make_gravity_effect() { return std::make_unique<Gravity>(); }

}  // namespace softdeca::fem
