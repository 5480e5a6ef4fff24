// Effect "gravity": the body force of a CHANGE of gravity. The captured neutral (the template,
// a scanned face) already hangs under the reference gravity g_ref = 1 g along -Y (upright head),
// so the rest state is its equilibrium; the effect adds only the difference:
//     E_grav(u) = - f . u,   f_a = sum_{e ∋ a} rho_e c_e V_e (g - g_ref) / 4     (lumped, per node a)
// ramped with the load parameter s (f -> s f). rho_e is the density of the tet's region
// (materials.fat / materials.muscle, kg/m^3 -> t/mm^3), V_e its rest volume, c_e in [0, 1] the
// share of the tet inside the skin (tet_shares_inside: the covering skin wrap bridges the face's
// concavities, and the tets between skin and wrap are no tissue), g in mm/s^2 (N = t mm/s^2). Lying on the back is g = 1 g along -Z (the face looks up, +Z): the change (0, +g, -g)
// pulls the soft tissue back and toward the crown; upside down (+Y) doubles the reference along
// +Y; g = g_ref adds nothing. A potential linear in u: gradient -f, Hessian 0.
#include "fem/effects/effect.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "fem/units.hpp"
#include "lhm/geometry.hpp"

namespace softdeca::fem {

Eigen::Vector3d reference_gravity() { return {0.0, -units::kStandardGravity, 0.0}; }

namespace {

using Corner = std::array<Eigen::Vector3d, 4>;

double tet_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  return std::abs(tet_signed_volume(a, b, c, d));  // core/mesh.hpp
}

/// Volume of {x in tet : phi(x) < 0} for phi linear with values phi[k] at the corners x[k]:
/// the tet cut by a plane. With the negative corners a.. and t_ij = phi_i / (phi_i - phi_j) the
/// cut point on edge ij: one negative corner a: the corner tet V t_ab t_ac t_ad; three: V minus
/// the positive corner's tet; two (a, b; c, d positive): the prism (a, P_ac, P_ad; b, P_bc,
/// P_bd), three tets.
double negative_volume(const Corner& x, const std::array<double, 4>& phi) {
  std::array<int, 4> neg{}, pos{};
  int nn = 0, np = 0;
  for (int k = 0; k < 4; ++k) (phi[k] < 0.0 ? neg[nn++] : pos[np++]) = k;
  const double V = tet_volume(x[0], x[1], x[2], x[3]);
  auto t = [&](int i, int j) { return phi[i] / (phi[i] - phi[j]); };
  auto cut = [&](int i, int j) -> Eigen::Vector3d { return x[i] + t(i, j) * (x[j] - x[i]); };
  if (nn == 0) return 0.0;
  if (nn == 4) return V;
  if (nn == 1) return V * t(neg[0], pos[0]) * t(neg[0], pos[1]) * t(neg[0], pos[2]);
  if (nn == 3) return V * (1.0 - t(pos[0], neg[0]) * t(pos[0], neg[1]) * t(pos[0], neg[2]));
  const int a = neg[0], b = neg[1], c = pos[0], d = pos[1];
  const Eigen::Vector3d P = cut(a, c), Q = cut(a, d), R = cut(b, c), S = cut(b, d);
  return tet_volume(x[a], P, Q, S) + tet_volume(x[a], P, R, S) + tet_volume(x[a], x[b], R, S);
}

/// negative_volume on the 1:8 split (four corner tets, the octahedron split along m02-m13)
/// `depth` times where the sign changes: the cut surface is planar only per leaf.
double inside_volume(const Corner& x, const std::array<double, 4>& phi, int depth, const lhm::SurfaceQuery& skin) {
  const bool all_in = phi[0] < 0 && phi[1] < 0 && phi[2] < 0 && phi[3] < 0;
  const bool all_out = phi[0] >= 0 && phi[1] >= 0 && phi[2] >= 0 && phi[3] >= 0;
  if (depth == 0 || all_in || all_out) return negative_volume(x, phi);
  // Corners 0..3, edge midpoints 4..9 = m01, m02, m03, m12, m13, m23.
  static constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  static constexpr int kChild[8][4] = {{0, 4, 5, 6}, {4, 1, 7, 8}, {5, 7, 2, 9}, {6, 8, 9, 3},
                                       {5, 8, 4, 6}, {5, 8, 6, 9}, {5, 8, 9, 7}, {5, 8, 7, 4}};
  std::array<Eigen::Vector3d, 10> p;
  std::array<double, 10> f;
  for (int k = 0; k < 4; ++k) p[k] = x[k], f[k] = phi[k];
  for (int m = 0; m < 6; ++m) {
    p[4 + m] = 0.5 * (x[kEdge[m][0]] + x[kEdge[m][1]]);
    f[4 + m] = skin.signed_distance(p[4 + m]);
  }
  double v = 0.0;
  for (const auto& c : kChild)
    v += inside_volume({p[c[0]], p[c[1]], p[c[2]], p[c[3]]}, {f[c[0]], f[c[1]], f[c[2]], f[c[3]]}, depth - 1, skin);
  return v;
}

constexpr int kShareRefinement = 2;  // 1:8 splits of a tet the skin crosses (its error falls ~4x per split)

const Eigen::Vector3d kReferenceGravity = reference_gravity();

class Gravity : public HeadEffect {
 public:
  // Once per identity: each tet's share inside the skin (the rest skin, model order).
  void build(HeadProblem& p) override { inside_skin_shares(p); }
  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const auto& a = s.materials.gravity.acceleration;
    g_ = Eigen::Vector3d(a[0], a[1], a[2]);
    if (!g_.allFinite()) throw InputError("materials", "gravity.acceleration", "expected 3 finite numbers (mm/s^2)");
    const double rho_fat = units::tonne_per_mm3_from_kg_per_m3(s.materials.fat.density);
    const double rho_muscle = units::tonne_per_mm3_from_kg_per_m3(s.materials.muscle.density);
    const TetMesh& m = p.model.mesh;
    const Eigen::Vector3d dg = g_ - kReferenceGravity;
    const std::vector<double>& share = inside_skin_shares(p);
    force_ = Eigen::VectorXd::Zero(3 * m.num_nodes());
    mass_ = shell_mass_ = fat_mass_ = muscle_mass_ = 0.0;
    for (int e = 0; e < m.num_tets(); ++e) {
      const bool fat = p.head.tets.region[e] == lhm::kFat;
      const double rho = fat ? rho_fat : rho_muscle;
      const double V = tet_signed_volume(m.V.row(m.T(e, 0)), m.V.row(m.T(e, 1)), m.V.row(m.T(e, 2)), m.V.row(m.T(e, 3)));
      const double tissue = rho * share[static_cast<std::size_t>(e)] * V;
      mass_ += tissue;
      (fat ? fat_mass_ : muscle_mass_) += tissue;
      shell_mass_ += rho * V;
      for (int k = 0; k < 4; ++k) force_.segment<3>(3 * m.T(e, k)) += 0.25 * tissue * dg;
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
            {"mass_kg_by_region", {{"fat", fat_mass_ * 1e3}, {"muscle", muscle_mass_ * 1e3}}},
            {"shell_mass_kg", shell_mass_ * 1e3},  // every tet whole, inside the skin or not
            {"inside_skin_share", shell_mass_ > 0 ? mass_ / shell_mass_ : 0.0},
            {"total_force_N", mass_ * dg.norm()}};
  }

 private:
  Eigen::Vector3d g_ = kReferenceGravity;
  Eigen::VectorXd force_;
  double mass_ = 0.0, shell_mass_ = 0.0, fat_mass_ = 0.0, muscle_mass_ = 0.0;  // t
};

}  // namespace

// phi_a = signed distance of node a to the skin (negative inside, CGAL AABB tree and
// Side_of_triangle_mesh), linear over each tet; c_e = |{phi < 0} in e| / V_e, each tet the skin
// crosses split 1:8 kShareRefinement times first.
std::vector<double> tet_shares_inside(const TetMesh& mesh, const TriMesh& skin) {
  const lhm::SurfaceQuery q(skin);
  std::vector<double> phi(static_cast<std::size_t>(mesh.num_nodes()));
  for (int n = 0; n < mesh.num_nodes(); ++n) phi[static_cast<std::size_t>(n)] = q.signed_distance(mesh.V.row(n).transpose());
  std::vector<double> share(static_cast<std::size_t>(mesh.num_tets()));
  for (int e = 0; e < mesh.num_tets(); ++e) {
    Corner x;
    std::array<double, 4> f;
    for (int k = 0; k < 4; ++k) {
      x[k] = mesh.V.row(mesh.T(e, k)).transpose();
      f[k] = phi[static_cast<std::size_t>(mesh.T(e, k))];
    }
    const double V = tet_volume(x[0], x[1], x[2], x[3]);
    share[static_cast<std::size_t>(e)] = V > 0 ? std::clamp(inside_volume(x, f, kShareRefinement, q) / V, 0.0, 1.0) : 0.0;
  }
  return share;
}

const std::vector<double>& inside_skin_shares(HeadProblem& p) {
  if (p.inside_skin_share.size() != static_cast<std::size_t>(p.model.mesh.num_tets()))
    p.inside_skin_share = tet_shares_inside(p.model.mesh, p.head.skin);
  return p.inside_skin_share;
}

std::unique_ptr<HeadEffect> make_gravity_effect() { return std::make_unique<Gravity>(); }

}  // namespace softdeca::fem
