// The procedural identity space: smooth shape modes over the template skin with a standard
// normal prior per coefficient (coefficients in units of sigma).
//
// Each mode k is a smooth displacement field D_k(x) (mm per sigma) of space, evaluated at the
// template skin vertices:  skin(c) = S + sum_k c_k D_k(S).  Fields are space warps rather than
// normal offsets, so thin parts (lips, lids, the oral pocket) move together and cannot cross:
// x -> x + sum_k c_k D_k(x) is injective while its displacement gradient stays below 1 in norm,
// which the magnitudes below keep at |c_k| <= 3 (largest single-mode gradient at 3 sigma: about
// 0.3). Sigmas follow adult anthropometric spreads (Farkas 1994 head and face measurements:
// head breadth SD ~6 mm, length ~7 mm, bigonial breadth ~6 mm, nose width ~3 mm, ...).
#include <functional>
#include <random>
#include <stdexcept>

#include "lhm/fields.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rig.hpp"

namespace softdeca::lhm {

using V3 = Eigen::Vector3d;
using fields::ellipsoid_bump;
using fields::ellipsoid_plateau;
using fields::smoothstep;

const std::vector<IdentityMode>& identity_modes() {
  static const std::vector<IdentityMode> modes = {
      {"head_width", 3.0, "X scaling about the midline: +-sigma mm per side (head breadth SD ~6 mm)"},
      {"head_length", 3.5, "Z scaling about the head centre: +-sigma mm at front and back (length SD ~7 mm)"},
      {"head_height", 3.0, "Y scaling about the head centre: +-sigma mm at top and bottom"},
      {"jaw_width", 3.0, "X scaling of the lower face (below the subnasale): sigma mm per side at the jaw angles"},
      {"chin_protrusion", 3.0, "forward (+Z) shift of the chin region by sigma mm"},
      {"nose_length", 2.5, "nose tip forward and down (projection and length) by sigma mm"},
      {"nose_width", 1.5, "X scaling of the nose: sigma mm per side at the alae (alar width SD ~3 mm)"},
      {"cheekbone_prominence", 2.5, "outward-forward shift of the zygomatic region by sigma mm"},
      {"forehead_slope", 4.0, "forward (+Z) shift of the upper forehead by sigma mm, zero at the glabella (more upright)"},
      {"lip_fullness", 1.5, "forward (+Z) shift of both lips by sigma mm"},
      {"soft_tissue_thickness", 2.0, "cylindrically outward shift of cheeks, jowls and chin by sigma mm (more fat)"},
      {"eye_spacing", 1.5, "lateral shift of each orbit region by sigma mm (intercanthal width SD ~3 mm)"},
      {"lower_face_height", 3.0, "downward shift of the chin and below by sigma mm (subnasale fixed)"},
      {"mouth_width", 1.5, "X scaling of the mouth region: sigma mm per corner"},
  };
  return modes;
}

const std::vector<std::string>& identity_mode_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& m : identity_modes()) n.push_back(m.name);
    return n;
  }();
  return names;
}

std::vector<Eigen::VectorXd> sample_identities(std::uint64_t seed, int count) {
  if (count < 0) throw std::invalid_argument("sample_identities: negative count");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Eigen::VectorXd> out;
  const Eigen::Index k = static_cast<Eigen::Index>(identity_modes().size());
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd c(k);
    for (Eigen::Index j = 0; j < k; ++j) c(j) = normal(rng);
    out.push_back(c);
  }
  return out;
}

RowMatX3d identity_mode_field(const HeadModel& tmpl, int mode) {
  const TriMesh& S = tmpl.skin;
  auto L = [&](const char* n) { return fields::landmark(tmpl, n); };
  const Eigen::RowVector3d lo = S.V.colwise().minCoeff(), hi = S.V.colwise().maxCoeff();
  const V3 centre = (0.5 * (lo + hi)).transpose();
  const V3 half = (0.5 * (hi - lo)).transpose();
  const double sigma = identity_modes().at(mode).sigma_mm;
  const std::string& name = identity_modes()[mode].name;

  const V3 chin = L("chin"), menton = L("menton"), nose_tip = L("nose_tip"), subnasale = L("subnasale");
  const V3 glabella = L("glabella"), upper_lip = L("upper_lip"), lower_lip = L("lower_lip");
  const V3 corner_L = L("mouth_corner_L"), corner_R = L("mouth_corner_R");
  const V3 nostril_L = L("nostril_L"), nostril_R = L("nostril_R");
  const V3 jaw_L = L("jaw_angle_L"), jaw_R = L("jaw_angle_R");
  const std::array<V3, 2> cheek{L("cheek_L"), L("cheek_R")}, zygion{L("zygion_L"), L("zygion_R")};
  const std::array<V3, 2> eye = tmpl.eyes.num_vertices() ? eyeball_centres(tmpl)
                                                          : std::array<V3, 2>{L("eye_centre_L"), L("eye_centre_R")};
  const V3 stomion(0, 0.5 * (upper_lip.y() + lower_lip.y()), 0.5 * (upper_lip.z() + lower_lip.z()));
  // Cheekbone centre: the skin vertex nearest the cheek-zygion midpoint (the midpoint itself
  // lies ~20 mm under the skin, where a 22 mm bump barely reached the surface).
  std::array<V3, 2> cheekbone;
  for (int s = 0; s < 2; ++s) {
    Eigen::Index i;
    (S.V.rowwise() - 0.5 * (cheek[s] + zygion[s]).transpose()).rowwise().squaredNorm().minCoeff(&i);
    cheekbone[s] = S.V.row(i).transpose();
  }
  const double mouth_hw = 0.5 * std::abs(corner_L.x() - corner_R.x());
  const double jaw_hw = 0.5 * std::abs(jaw_L.x() - jaw_R.x());
  const double nose_hw = 0.5 * std::abs(nostril_L.x() - nostril_R.x());

  std::function<V3(const V3&)> D;
  if (name == "head_width") D = [&](const V3& x) -> V3 { return V3(sigma * x.x() / half.x(), 0, 0); };
  else if (name == "head_length") D = [&](const V3& x) -> V3 { return V3(0, 0, sigma * (x.z() - centre.z()) / half.z()); };
  else if (name == "head_height") D = [&](const V3& x) -> V3 { return V3(0, sigma * (x.y() - centre.y()) / half.y(), 0); };
  else if (name == "jaw_width")
    D = [&](const V3& x) -> V3 {
      const double lower = 1.0 - smoothstep(stomion.y() - 10.0, subnasale.y(), x.y());
      return V3(sigma * x.x() / jaw_hw * lower, 0, 0);
    };
  else if (name == "chin_protrusion")
    D = [&](const V3& x) -> V3 { return V3(0, 0, sigma) * ellipsoid_bump(x, 0.5 * (chin + menton), V3(32, 26, 32)); };
  else if (name == "nose_length")
    D = [&](const V3& x) -> V3 { return V3(0, -0.4, 0.92) * sigma * ellipsoid_bump(x, nose_tip, V3(18, 22, 20)); };
  else if (name == "nose_width")
    D = [&](const V3& x) -> V3 {
      // Plateau over the alae (a bump centred between them fell to ~0.3 at the alae).
      return V3(sigma * x.x() / nose_hw, 0, 0) *
             ellipsoid_plateau(x, 0.5 * (nostril_L + nostril_R), V3(nose_hw + 10, 20, 20), 0.5);
    };
  else if (name == "cheekbone_prominence")
    D = [&](const V3& x) -> V3 {
      V3 d = V3::Zero();
      for (int s = 0; s < 2; ++s)
        d += V3((s == 0 ? 1 : -1) * 0.7, 0, 0.7) * sigma * ellipsoid_bump(x, cheekbone[s], V3(22, 20, 22));
      return d;
    };
  else if (name == "forehead_slope")
    D = [&](const V3& x) -> V3 {
      return V3(0, 0, sigma) * smoothstep(glabella.y(), glabella.y() + 70.0, x.y()) *
             smoothstep(centre.z(), centre.z() + 50.0, x.z());
    };
  else if (name == "lip_fullness")
    D = [&](const V3& x) -> V3 { return V3(0, 0, sigma) * ellipsoid_plateau(x, stomion, V3(mouth_hw + 8, 16, 16), 0.35); };
  else if (name == "soft_tissue_thickness")
    D = [&](const V3& x) -> V3 {
      V3 radial(x.x(), 0, x.z() - centre.z());
      radial.normalize();
      const V3 lower_face(0, 0.5 * (stomion.y() + glabella.y()) - 15.0, centre.z() + 0.6 * half.z());
      return sigma * radial * ellipsoid_bump(x, lower_face, V3(90, 70, 80));
    };
  else if (name == "eye_spacing")
    D = [&](const V3& x) -> V3 {
      V3 d = V3::Zero();
      // Plateau: the lids lie ~1.1 eyeball radii from the centre, where a bump had fallen to ~0.1.
      for (int s = 0; s < 2; ++s)
        d += V3((s == 0 ? 1 : -1) * sigma, 0, 0) * ellipsoid_plateau(x, eye[s], V3(24, 24, 26), 0.55);
      return d;
    };
  else if (name == "lower_face_height")
    D = [&](const V3& x) -> V3 { return V3(0, -sigma, 0) * (1.0 - smoothstep(menton.y(), subnasale.y(), x.y())); };
  else if (name == "mouth_width")
    D = [&](const V3& x) -> V3 {
      return V3(sigma * x.x() / mouth_hw, 0, 0) * ellipsoid_plateau(x, stomion, V3(mouth_hw + 10, 18, 20), 0.3);
    };
  else throw std::logic_error("identity mode without a field: " + name);

  RowMatX3d out(S.num_vertices(), 3);
  for (int v = 0; v < S.num_vertices(); ++v) out.row(v) = D(S.V.row(v).transpose()).transpose();
  return out;
}

TriMesh identity_skin(const HeadModel& tmpl, const Eigen::VectorXd& coeffs) {
  const int k = static_cast<int>(identity_modes().size());
  if (coeffs.size() > k)
    throw std::invalid_argument("identity_skin: " + std::to_string(coeffs.size()) + " coefficients for " +
                                std::to_string(k) + " modes");
  if (!coeffs.allFinite()) throw std::invalid_argument("identity_skin: non-finite coefficient");
  TriMesh skin = tmpl.skin;
  for (int i = 0; i < coeffs.size(); ++i)
    if (coeffs(i) != 0.0) skin.V += coeffs(i) * identity_mode_field(tmpl, i);
  return skin;
}

}  // namespace softdeca::lhm
