// Effect "muscles": shape targeting. Every muscle-layer tet (not only those with a muscle id, see
// fem/activation.hpp for why) gets the rest-shape change
//     A_e(s w) = exp(s P_m(L_e(w)))                             (muscle layer, stiffness k_m E)
// and every fat tet the share f = materials.fat_targeting of it
//     A_e(s w) = exp(s P_f(f L_e(w)))                           (fat, its own passive material)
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
// The blend L_e(w) (-softdeca_target_blend, default "extension"; docs/stability.md):
//     "extension": the target of the blended volumetric extension u(w) = sum_i w_i u_i,
//                  L~_e = log polar_stretch(I + grad u(w))  (stretches clamped to the range, tets
//                  with det(I + grad u(w)) <= 0 filled from their face neighbours as in the
//                  activation), then bounded by the strongest weighted shape of the tet:
//                  L_e = L~_e min(1, max_i |w_i| |log S_ie|_F / |L~_e|_F).
//                  One displacement field gives targets compatible with one another (the
//                  sum of log-stretches is the stretch of no field: on the imported ICT rig the
//                  52 shapes' co-directional compressions over the mandible's border summed to
//                  log-stretch -5.45); a single shape at weight 1 keeps its stored target.
//     "sum":       L_e = sum_i w_i log S_ie (before 2026-12-21).
// -softdeca_target_inside_skin 1 (default 0: every tet whole): tets outside the rest skin (the
// covering skin wrap bridges the face's concavities, so the tets between skin and wrap are no
// tissue) target only their share inside it, L_e -> c_e L_e, c_e = inside_skin_shares (as gravity
// weights its mass). Why: no skin vertex constrains their extension, which there extrapolates the
// tissue's gradient beyond the skin; where the skin lies 4 mm over a wrap moving 11-14 mm (the
// imported ICT rig's angle of the mandible) it moved a node outside the skin 14 mm forward and
// inverted the extension and the solution there. Opt-in: it costs the template's jaw frames rig
// share (docs/stability.md, "Tets outside the skin").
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
#include "fem/petsc_util.hpp"

namespace softdeca::fem {
namespace {

Eigen::Matrix3d unpack(const Vec6& v) {
  Eigen::Matrix3d M;
  M << v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2];
  return M;
}
/// ||L||_F of a packed symmetric 3x3 (off-diagonals counted twice).
double frobenius(const Eigen::Ref<const Vec6>& L) {
  return std::sqrt(L.head<3>().squaredNorm() + 2.0 * L.tail<3>().squaredNorm());
}
Vec6 pack(const Eigen::Matrix3d& M) {
  Vec6 v;
  v << M(0, 0), M(1, 1), M(2, 2), M(0, 1), M(1, 2), M(0, 2);
  return v;
}

/// Eigen-decomposition L = Q diag(lambda) Q^T of a blended log-stretch, then of its target
/// (plausible_target), for exp(s L) without another eigen-solve (Muscles::apply).
struct TargetEigen {
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lambda = Eigen::Vector3d::Zero();
  bool valid = false;
};

/// The projection P of the file comment: trace-free (Q(L)) and scaled into [-log hi, log hi]
/// (isochoric), or eigenvalues clamped to [log lo, log hi]. lo < 1 < hi. thickness: the unit
/// direction n of Q "thickness", or null for "deviatoric". eig: on entry L's decomposition where
/// known (valid; the blend's, from the polar stretch), on return the target's. Q "deviatoric",
/// the clamp and the scale keep L's eigenvectors, so only Q "thickness" and an unknown
/// decomposition solve a 3x3 eigen-problem.
Vec6 plausible_target(Vec6 L, bool isochoric, const Eigen::Vector3d* thickness, double lo, double hi,
                      TargetEigen& eig) {
  bool known = eig.valid;
  eig.valid = false;
  if (isochoric) {
    const double trace = L.head<3>().sum();
    if (thickness) {
      L -= trace * pack(*thickness * thickness->transpose());
      known = false;
    } else {
      L.head<3>().array() -= trace / 3.0;
      eig.lambda.array() -= trace / 3.0;
    }
  }
  if (L.isZero(0.0)) return L;
  if (!known) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(unpack(L));
    eig.Q = es.eigenvectors();
    eig.lambda = es.eigenvalues();
  }
  const Eigen::Vector3d e = eig.lambda;
  Vec6 target;
  if (isochoric) {
    const double limit = std::min(-std::log(lo), std::log(hi));
    const double largest = e.cwiseAbs().maxCoeff();
    const bool unchanged = !(largest > limit);
    target = unchanged ? L : Vec6(L * (limit / largest));
    if (!unchanged) eig.lambda = e * (limit / largest);
  } else {
    const Eigen::Vector3d c = e.cwiseMax(std::log(lo)).cwiseMin(std::log(hi));
    const bool unchanged = (c == e);
    target = unchanged ? L : pack(eig.Q * c.asDiagonal() * eig.Q.transpose());
    eig.lambda = c;
  }
  eig.valid = true;
  return target;
}

/// -softdeca_target_blend: "extension" (default) or "sum" (the file comment).
bool blend_from_extension() {
  char v[32] = "extension";
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, "-softdeca_target_blend", v, sizeof v, &set));
  const std::string name(v);
  if (name != "extension" && name != "sum")
    throw InputError("options", "-softdeca_target_blend", "expected \"extension\" or \"sum\", got \"" + name + "\"");
  return name == "extension";
}

/// The targeted tets' rows of T (index m of the activation's targeted_tets).
RowMatX4i targeted_rows(const RowMatX4i& T, const Eigen::VectorXi& targeted) {
  RowMatX4i out(targeted.size(), 4);
  for (Eigen::Index m = 0; m < targeted.size(); ++m) out.row(m) = T.row(targeted[m]);
  return out;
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
    PetscBool inside = PETSC_FALSE, set = PETSC_FALSE;
    SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_target_inside_skin", &inside, &set));
    inside_share_.clear();
    outside_skin_tets_ = 0;
    if (inside) {
      const std::vector<double>& share = inside_skin_shares(p);
      inside_share_.resize(static_cast<std::size_t>(M));
      for (Eigen::Index m = 0; m < M; ++m) {
        inside_share_[static_cast<std::size_t>(m)] = share[static_cast<std::size_t>(data_.targeted_tets[m])];
        if (inside_share_[static_cast<std::size_t>(m)] < 1.0) ++outside_skin_tets_;
      }
    }
    from_extension_ = blend_from_extension();
    if (!from_extension_) return;
    rest_Dm_inv_.resize(static_cast<std::size_t>(M));
    const RowMatX3d& X = p.head.tets.mesh.V;
    for (Eigen::Index m = 0; m < M; ++m) {
      const Eigen::RowVector4i t = p.head.tets.mesh.T.row(data_.targeted_tets[m]);
      Eigen::Matrix3d Dm;
      for (int a = 0; a < 3; ++a) Dm.col(a) = (X.row(t[a + 1]) - X.row(t[0])).transpose();
      rest_Dm_inv_[static_cast<std::size_t>(m)] = Dm.inverse();
    }
    shape_norm_.resize(M, 52);
    for (int i = 0; i < 52; ++i)
      for (Eigen::Index m = 0; m < M; ++m) shape_norm_(m, i) = frobenius(data_.log_stretch[i].row(m).transpose());
    neighbours_ = tet_face_neighbours(targeted_rows(p.head.tets.mesh.T, data_.targeted_tets));
  }
  // "extension" blend of the file comment into blended_log_: per targeted tet F = Ds Dm^-1 of
  // the blended extension, L~ = log polar_stretch(F) (clamped), inverted tets filled from their
  // neighbours, then L = L~ min(1, max_i |w_i| |log S_i|_F / |L~|_F). L~ is formed from the one
  // eigen-solve of F^T F (log S = Q diag(log clamp(sqrt sigma)) Q^T; the same matrix as
  // sym_log(polar_stretch(F)) to rounding, one eigen-solve instead of two), and that
  // decomposition is kept in target_eigen_ for the projection and exp of begin_sample/apply.
  void blend_extension(const HeadProblem& p, const std::array<double, 52>& w) {
    const RowMatX3d u = data_.blend_extensions(w);
    const RowMatX3d& X = p.head.tets.mesh.V;
    const RowMatX4i& T = p.head.tets.mesh.T;
    const ActivationOptions range;
    const Eigen::Index M = data_.targeted_tets.size();
    std::vector<char> valid(static_cast<std::size_t>(M), 1);
    for (Eigen::Index m = 0; m < M; ++m) {
      const Eigen::RowVector4i t = T.row(data_.targeted_tets[m]);
      Eigen::Matrix3d Ds;
      for (int a = 0; a < 3; ++a)
        Ds.col(a) = (X.row(t[a + 1]) - X.row(t[0])).transpose() + (u.row(t[a + 1]) - u.row(t[0])).transpose();
      const Eigen::Matrix3d F = Ds * rest_Dm_inv_[static_cast<std::size_t>(m)];
      TargetEigen& eig = target_eigen_[static_cast<std::size_t>(m)];
      eig.valid = false;
      if (!(F.determinant() > 0.0)) {
        valid[static_cast<std::size_t>(m)] = 0;
        continue;
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(F.transpose() * F);
      const Eigen::Vector3d stretch =
          es.eigenvalues().cwiseMax(0.0).cwiseSqrt().cwiseMax(range.min_stretch).cwiseMin(range.max_stretch);
      eig = {es.eigenvectors(), stretch.array().log(), true};
      blended_log_.row(m) = pack(eig.Q * eig.lambda.asDiagonal() * eig.Q.transpose()).transpose();
    }
    fill_from_neighbours(blended_log_, valid, neighbours_);
    // max_i |w_i| |log S_im|_F, column by column over the shapes with a weight (shape_norm_ is
    // column-major; the shapes without one add 0 to a max over non-negative terms).
    Eigen::VectorXd strongest = Eigen::VectorXd::Zero(M);
    for (int i = 0; i < 52; ++i)
      if (w[i] != 0.0) strongest = strongest.cwiseMax(std::abs(w[i]) * shape_norm_.col(i));
    bounded_tets_ = 0;
    for (Eigen::Index m = 0; m < M; ++m) {
      const double norm = frobenius(blended_log_.row(m).transpose());
      // The tolerance keeps a single shape at weight 1 unbounded (its L~ is its stored target
      // to rounding).
      if (norm > strongest[m] * (1.0 + 1e-12)) {
        blended_log_.row(m) *= strongest[m] / norm;
        target_eigen_[static_cast<std::size_t>(m)].lambda *= strongest[m] / norm;
        ++bounded_tets_;
      }
    }
  }
  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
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
    target_eigen_.assign(static_cast<std::size_t>(M), TargetEigen{});  // valid = false: not known
    if (from_extension_) blend_extension(p, s.weights);
    else
      for (int i = 0; i < 52; ++i)
        if (s.weights[i] != 0.0) blended_log_ += s.weights[i] * data_.log_stretch[i];
    const ActivationOptions range;
    for (Eigen::Index m = 0; m < M; ++m) {
      TargetEigen& eig = target_eigen_[static_cast<std::size_t>(m)];
      if (in_fat_[m]) blended_log_.row(m) *= f, eig.lambda *= f;
      if (!inside_share_.empty()) {
        blended_log_.row(m) *= inside_share_[static_cast<std::size_t>(m)];
        eig.lambda *= inside_share_[static_cast<std::size_t>(m)];
      }
      const bool isochoric = in_fat_[m] ? s.materials.isochoric_fat : s.materials.isochoric_muscle;
      const Eigen::Vector3d* n = along_thickness ? &thickness_[static_cast<std::size_t>(m)] : nullptr;
      blended_log_.row(m) =
          plausible_target(blended_log_.row(m).transpose(), isochoric, n, range.min_stretch, range.max_stretch, eig)
              .transpose();
    }
  }
  // Multiplies A_e into the rest transform (identity unless another effect wrote one):
  // exp(s a L) = Q diag(exp(s a lambda)) Q^T from the target's decomposition L = Q diag(lambda)
  // Q^T that begin_sample kept (plausible_target), no 3x3 eigen-solve per tet and load step.
  void apply(double s, HeadProblem& p) override {
    for (Eigen::Index m = 0; m < blended_log_.rows(); ++m) {
      const double a = p.activation_scale.empty() ? 1.0 : p.activation_scale[data_.targeted_tets[m]];  // "paralysis"
      const Vec6 L = s * a * blended_log_.row(m).transpose();
      if (L.isZero(0.0)) continue;
      const TargetEigen& eig = target_eigen_[static_cast<std::size_t>(m)];
      Mat3& A = p.model.rest_transform[data_.targeted_tets[m]];
      A = (eig.valid ? sym_exp_of_eigen(eig.Q, (s * a) * eig.lambda) : sym_exp(L)) * A;
    }
  }
  bool uses_rest_transform() const override { return true; }
  Json report() const override {
    Json j = data_.to_json();
    const long long fat = std::count(in_fat_.begin(), in_fat_.end(), 1);
    j["actuated_tets"] = static_cast<long long>(in_fat_.size()) - fat;  // muscle layer, k_m E_muscle
    j["fat_tets"] = fat;                                                // follow fat_targeting
    j["target_blend"] = from_extension_ ? "extension" : "sum";
    j["blend_bounded_tets"] = bounded_tets_;  // last sample: tets scaled to their strongest shape
    j["target_inside_skin"] = !inside_share_.empty();
    j["outside_skin_tets"] = outside_skin_tets_;  // targeted tets partly or wholly outside the rest skin
    return j;
  }

 private:
  ActivationData data_;
  std::vector<char> in_fat_;  ///< per targeted tet: 1 for fat (follows the share fat_targeting)
  RowMatX6d blended_log_;
  bool from_extension_ = true;                  ///< -softdeca_target_blend extension (else sum)
  Eigen::MatrixXd shape_norm_;                  ///< #M by 52: |log S_im|_F ("extension" only)
  std::vector<std::array<int, 4>> neighbours_;  ///< face neighbours by targeted index m
  long long bounded_tets_ = 0;                  ///< tets of the last sample scaled to their strongest shape
  std::vector<double> inside_share_;            ///< per targeted tet: its share inside the rest skin (empty: 1)
  long long outside_skin_tets_ = 0;             ///< targeted tets with inside_share_ < 1
  std::vector<TargetEigen> target_eigen_;  ///< per targeted tet: blended_log_'s decomposition where kept
  std::vector<Eigen::Vector3d> thickness_;  ///< per targeted tet: n of Q "thickness" (empty: not layered)
  std::vector<Eigen::Matrix3d> rest_Dm_inv_;  ///< per targeted tet: Dm^-1 of the rest shape ("extension" only)
};

}  // namespace

std::unique_ptr<HeadEffect> make_muscles_effect() { return std::make_unique<Muscles>(); }

}  // namespace softdeca::fem
