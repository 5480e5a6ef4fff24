// Effect "muscles": shape targeting. Every muscle-layer tet (not only those with a muscle id, see
// fem/activation.hpp for why) gets the rest-shape change
//     A_e(s w) = exp(s P_m(sum_i w_i log S_ie))                 (muscle layer, stiffness k_m E)
// and every fat tet the share f = materials.fat_targeting of it
//     A_e(s w) = exp(s P_f(f sum_i w_i log S_ie))               (fat, its own passive material)
// at load parameter s (activation data: fem/activation.hpp), i.e. the energy det(A) Psi(F A^-1)
// of fem/muscle_term.hpp. f = 0: passive fat dragged by the muscle layer; f = 1: the whole soft
// tissue targets the blendshape (volumetric blendshapes, Ichim et al. 2016).
// P (per region, per sample) keeps the blend tissue-plausible:
//     isochoric:  L -> c Q(L)   (det A = 1; materials.isochoric_muscle (default on), isochoric_fat
//                 (default off)), c = min(1, log(max_stretch) / max |eig Q(L)|) (a scale, so the
//                 trace stays 0), Q per materials.isochoric_projection:
//                   "deviatoric": Q(L) = L - tr(L)/3 I
//                   "thickness":  Q(L) = L - tr(L) n n^T, n = grad(phi)/|grad(phi)| on the tet, phi
//                                 the node's shell index (0 skull wrap .. 2K skin wrap): t^T Q t =
//                                 t^T L t for every t orthogonal to n, n^T Q n = L_nn - tr(L)
//     otherwise:  eigenvalues of L clamped to [log min_stretch, log max_stretch]
// with [min_stretch, max_stretch] the activation's range (ActivationOptions): each shape's target
// lies in it, a sum of many shapes (all 52 at 1) would not.
// The activation data is computed (or loaded from activation_cache_file()) in build(), so scenes
// without muscles never pay for it.
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"

namespace softdeca::fem {
namespace {

Eigen::Matrix3d unpack(const Vec6& v) {
  Eigen::Matrix3d M;
  M << v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2];
  return M;
}
Vec6 pack(const Eigen::Matrix3d& M) {
  Vec6 v;
  v << M(0, 0), M(1, 1), M(2, 2), M(0, 1), M(1, 2), M(0, 2);
  return v;
}

/// Eigen-decomposition L = Q diag(lambda) Q^T of a returned target, kept when it is exactly the
/// one sym_exp(L) would solve for (the target left unchanged by P).
struct TargetEigen {
  Eigen::Matrix3d Q;
  Eigen::Vector3d lambda;
  bool valid = false;
};

/// The projection P of the file comment: trace-free (Q(L)) and scaled into [-log hi, log hi]
/// (isochoric), or eigenvalues clamped to [log lo, log hi]. lo < 1 < hi. thickness: the unit
/// direction n of Q "thickness", or null for "deviatoric".
Vec6 plausible_target(Vec6 L, bool isochoric, const Eigen::Vector3d* thickness, double lo, double hi,
                      TargetEigen& eig) {
  eig.valid = false;
  if (isochoric) {
    const double trace = L.head<3>().sum();
    if (thickness) L -= trace * pack(*thickness * thickness->transpose());
    else L.head<3>().array() -= trace / 3.0;
  }
  if (L.isZero(0.0)) return L;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(unpack(L));
  const Eigen::Vector3d e = es.eigenvalues();
  bool unchanged;
  Vec6 target;
  if (isochoric) {
    const double limit = std::min(-std::log(lo), std::log(hi));
    const double largest = e.cwiseAbs().maxCoeff();
    unchanged = !(largest > limit);
    target = unchanged ? L : Vec6(L * (limit / largest));
  } else {
    const Eigen::Vector3d c = e.cwiseMax(std::log(lo)).cwiseMin(std::log(hi));
    unchanged = (c == e);
    target = unchanged ? L : pack(es.eigenvectors() * c.asDiagonal() * es.eigenvectors().transpose());
  }
  if (unchanged) eig = {es.eigenvectors(), e, true};
  return target;
}

/// Shell index phi of every node of a layered model (build_tet_layers: node s * nw + v is wrap
/// vertex v on shell s, 0 = skull wrap .. 2K = skin wrap; the mouth cut appends copies at the
/// position of their original). Empty when the nodes do not have that structure.
std::vector<double> shell_index(const lhm::HeadModel& head) {
  const RowMatX3d& V = head.tets.mesh.V;
  const Eigen::Index nw = head.skull_wrap.num_vertices(), layered = nw * (2 * head.tets.layers_per_tissue + 1);
  if (nw == 0 || V.rows() < layered) return {};
  std::vector<double> phi(static_cast<std::size_t>(V.rows()), -1.0);
  for (Eigen::Index i = 0; i < layered; ++i) phi[static_cast<std::size_t>(i)] = static_cast<double>(i / nw);
  for (Eigen::Index c = layered; c < V.rows(); ++c) {  // the cut's copies: tens of nodes
    for (Eigen::Index i = 0; i < layered && phi[static_cast<std::size_t>(c)] < 0.0; ++i)
      if (V.row(i) == V.row(c)) phi[static_cast<std::size_t>(c)] = phi[static_cast<std::size_t>(i)];
    if (phi[static_cast<std::size_t>(c)] < 0.0) return {};
  }
  return phi;
}

/// Per targeted tet the unit through-the-layers direction n = grad(phi) / |grad(phi)|, with
/// grad(phi) = Dm^-T (phi_1 - phi_0, phi_2 - phi_0, phi_3 - phi_0), Dm = [x_1 - x_0, x_2 - x_0,
/// x_3 - x_0]. Empty (Q falls back to "deviatoric", with a warning) for a model without shells.
std::vector<Eigen::Vector3d> thickness_directions(const lhm::HeadModel& head, const Eigen::VectorXi& tets) {
  const std::vector<double> phi = shell_index(head);
  if (phi.empty()) {
    log::warn("muscles: the model's nodes are not layered shells; isochoric_projection \"thickness\" acts as \"deviatoric\"");
    return {};
  }
  const RowMatX3d& V = head.tets.mesh.V;
  std::vector<Eigen::Vector3d> n(static_cast<std::size_t>(tets.size()));
  for (Eigen::Index m = 0; m < tets.size(); ++m) {
    const auto T = head.tets.mesh.T.row(tets[m]);
    Eigen::Matrix3d Dm;
    Eigen::Vector3d dphi;
    for (int k = 0; k < 3; ++k) {
      Dm.col(k) = (V.row(T[k + 1]) - V.row(T[0])).transpose();
      dphi[k] = phi[static_cast<std::size_t>(T[k + 1])] - phi[static_cast<std::size_t>(T[0])];
    }
    const Eigen::Vector3d g = Dm.transpose().partialPivLu().solve(dphi);
    n[static_cast<std::size_t>(m)] = g.norm() > 0.0 ? Eigen::Vector3d(g.normalized()) : Eigen::Vector3d::Zero();
  }
  return n;
}

class Muscles : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    data_ = load_or_compute_activation(p.head, activation_cache_file(), {}, &p.skull);
    const Eigen::Index M = data_.targeted_tets.size();
    in_fat_.assign(static_cast<std::size_t>(M), 0);
    for (Eigen::Index m = 0; m < M; ++m) {
      const int e = data_.targeted_tets[m];
      if (p.head.tets.region[e] == lhm::kMuscleLayer) p.model.tet_material[e] = HeadProblem::kActuatedMaterial;
      else in_fat_[m] = 1;
    }
    thickness_ = thickness_directions(p.head, data_.targeted_tets);
  }
  void begin_sample(HeadProblem&, const SampleSetup& s) override {
    const double f = s.materials.fat_targeting;
    if (!(f >= 0.0 && f <= 1.0))
      throw InputError("materials", "materials.fat_targeting", "expected 0 <= fat_targeting <= 1, got " + std::to_string(f));
    const std::string& projection = s.materials.isochoric_projection;
    if (projection != "deviatoric" && projection != "thickness")
      throw InputError("materials", "materials.isochoric_projection",
                       "expected \"deviatoric\" or \"thickness\", got \"" + projection + "\"");
    const bool along_thickness = projection == "thickness" && !thickness_.empty();
    const Eigen::Index M = data_.targeted_tets.size();
    blended_log_ = RowMatX6d::Zero(M, 6);
    target_eigen_.resize(static_cast<std::size_t>(M));
    for (int i = 0; i < 52; ++i)
      if (s.weights[i] != 0.0) blended_log_ += s.weights[i] * data_.log_stretch[i];
    const ActivationOptions range;
    for (Eigen::Index m = 0; m < M; ++m) {
      if (in_fat_[m]) blended_log_.row(m) *= f;
      const bool isochoric = in_fat_[m] ? s.materials.isochoric_fat : s.materials.isochoric_muscle;
      const Eigen::Vector3d* n = along_thickness ? &thickness_[static_cast<std::size_t>(m)] : nullptr;
      blended_log_.row(m) = plausible_target(blended_log_.row(m).transpose(), isochoric, n, range.min_stretch,
                                             range.max_stretch, target_eigen_[static_cast<std::size_t>(m)])
                                .transpose();
    }
  }
  // Multiplies A_e into the rest transform (identity unless another effect wrote one). At
  // s a = 1 (the warm start's single load step, no paralysis) L is the target itself, whose
  // eigen-decomposition begin_sample kept: exp from it is bitwise sym_exp(L), one 3x3 eigen-solve
  // per tet fewer.
  void apply(double s, HeadProblem& p) override {
    for (Eigen::Index m = 0; m < blended_log_.rows(); ++m) {
      const double a = p.activation_scale.empty() ? 1.0 : p.activation_scale[data_.targeted_tets[m]];  // "paralysis"
      const Vec6 L = s * a * blended_log_.row(m).transpose();
      if (L.isZero(0.0)) continue;
      const TargetEigen& eig = target_eigen_[static_cast<std::size_t>(m)];
      Mat3& A = p.model.rest_transform[data_.targeted_tets[m]];
      A = (s * a == 1.0 && eig.valid ? sym_exp_of_eigen(eig.Q, eig.lambda) : sym_exp(L)) * A;
    }
  }
  bool uses_rest_transform() const override { return true; }
  Json report() const override {
    Json j = data_.to_json();
    const long long fat = std::count(in_fat_.begin(), in_fat_.end(), 1);
    j["actuated_tets"] = static_cast<long long>(in_fat_.size()) - fat;  // muscle layer, k_m E_muscle
    j["fat_tets"] = fat;                                                // follow fat_targeting
    return j;
  }

 private:
  ActivationData data_;
  std::vector<char> in_fat_;  ///< per targeted tet: 1 for fat (follows the share fat_targeting)
  RowMatX6d blended_log_;
  std::vector<TargetEigen> target_eigen_;  ///< per targeted tet: blended_log_'s decomposition where kept
  std::vector<Eigen::Vector3d> thickness_;  ///< per targeted tet: n of Q "thickness" (empty: not layered)
};

}  // namespace

std::unique_ptr<HeadEffect> make_muscles_effect() { return std::make_unique<Muscles>(); }

}  // namespace softdeca::fem
