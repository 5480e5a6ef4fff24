#pragma once
// Activation data of shape-targeting muscles (DESIGN.md §4), computed once per identity.
//
// 1. Volumetric extension: for each of the 52 blendshapes, the skin displacement D_i (#S by 3) is
//    extended to tet-node displacements u (#N by 3) minimising the harmonic (P1 Laplacian) energy
//    with the embedded skin as a soft least-squares constraint and the skull wrap as a hard one:
//        min_u  sum_e V_e |grad u|_e^2 + alpha sum_s |sum_k b_sk u_{t_s k} - D_i,s|^2
//        u = 0 on fixed skull-wrap nodes,  u = (share of the) jaw motion of shape i on jaw nodes
//    (the FEM's own Dirichlet set, fem/skull_constraints.hpp: seam blend, unsupported nodes free)
//    alpha = skin_weight * trace(L) / trace(B^T B) (so skin_weight is dimensionless). The three
//    axes decouple: one scalar SPD system (free nodes), factored once (PETSc KSP, default
//    preonly + Cholesky, options prefix "activation_"), 156 right-hand sides.
// 2. Per soft-tissue tet e and blendshape i: F_ie = I + grad u_i, polar stretch
//    S_ie = sqrt(F^T F), stored as log S_ie (6 numbers: xx, yy, zz, xy, yz, xz). Principal
//    stretches outside the tissue-plausible [min_stretch, max_stretch] = [0.5, 2] are clamped
//    to it; pairs whose extension is inverted (det F <= 0: skin constraints the volume cannot
//    meet) take the mean log S of their face neighbours, front by front from the valid tets
//    (rest shape only where no valid tet reaches).
// 3. Blending: A_e(w) = exp(sum_i w_i log S_ie), symmetric positive definite by construction.
// 4. The node extensions u_i of step 1 are kept (and cached): the head solve starts from
//    X + sum_i w_i u_i (fem/head_solver.hpp, warm start) and the skin detail layer adds
//    D(w) - B sum_i w_i u_i, the part of the rig's motion the tets cannot carry.
//
// Targeted tets = EVERY soft-tissue tet, fat and muscle layer. The "muscles" effect
// (effects/muscles.cpp) actuates the muscle layer with the full target (stiffness k_m E_muscle)
// and lets the fat follow a share `fat_targeting` of it (HeadMaterials; 1 = the whole tissue
// targets the blendshape as in volumetric blendshapes, 0 = passive fat). Why not the muscle tubes
// alone, or the muscle layer alone: the tubes hit ~800 of 61,440 tets of the level-4 template,
// and with passive fat the skin, which lies in the fat, followed only 40-70 % of the rig's motion
// on the sphere head even at k_m = 100 (docs/fem-head.md). The muscle id stays an anatomical tag
// for per-muscle effects (paralysis, local materials).
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "fem/skull_constraints.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// Version of the activation algorithm and of activation.h5's layout (part of the cache key).
inline constexpr int kActivationVersion = 8;  // 2: all muscle-layer tets, skull constraints; 3/4: inverted/clamped -> rest; 5: every tet, clamped kept; 6: [0.5, 2], inverted filled from neighbours; 7: + node extensions u_i; 8: skin_weight 100 -> 3 (jaw shapes 100)

using Vec6 = Eigen::Matrix<double, 6, 1>;
using RowMatX6d = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

/// log of a symmetric positive definite 3x3 as (xx, yy, zz, xy, yz, xz).
Vec6 sym_log(const Eigen::Matrix3d& S);
/// exp of the symmetric matrix given by (xx, yy, zz, xy, yz, xz).
Eigen::Matrix3d sym_exp(const Vec6& L);
/// exp of Q diag(lambda) Q^T (Q orthonormal): what sym_exp computes from its eigen-decomposition,
/// bitwise, so a caller that already holds the decomposition need not solve it again.
Eigen::Matrix3d sym_exp_of_eigen(const Eigen::Matrix3d& Q, const Eigen::Vector3d& lambda);
/// Face neighbours of every tet (up to 4 tet indices; -1 where the face is on the boundary).
std::vector<std::array<int, 4>> tet_face_neighbours(const RowMatX4i& T);
/// Fills the rows of L whose `known` flag is 0 from their face neighbours, front by front (the
/// mean log-stretch of the known neighbours; tets no known tet reaches keep their row). Returns
/// the number of rows filled.
int fill_from_neighbours(RowMatX6d& L, std::vector<char> known, const std::vector<std::array<int, 4>>& nb);
/// Polar stretch sqrt(F^T F) with eigenvalues clamped to [lo, hi]; `clamped` set when it had to.
Eigen::Matrix3d polar_stretch(const Eigen::Matrix3d& F, double lo, double hi, bool* clamped = nullptr);

struct ActivationOptions {
  /// Relative weight of the embedded-skin constraint (> 0) for every shape but the four jaw
  /// shapes, which take jaw_skin_weight; -softdeca_activation_skin_weight W and
  /// -softdeca_activation_jaw_skin_weight W override them in load_or_compute_activation. 3 since
  /// activation v8 (100 before): the tighter fit folded the thin tets at the mouth corners, which
  /// the solve cannot follow; the jaw shapes keep 100, with 3 jawOpen = 1 inverts tets under the
  /// chin at L5-K1 (docs/fem-head.md, "The extension's skin weight and the smile").
  double skin_weight = 3.0;
  double jaw_skin_weight = 100.0;
  double min_stretch = 0.5, max_stretch = 2.0;  ///< tissue-plausible principal stretches (0 < min < 1 < max)
};

/// The 52 volumetric extensions u_i of step 1, each #N by 3 (node displacements, mm; the jaw
/// shapes include their skull-wrap motion at weight 1). Shared, never copied: every copy of an
/// ActivationData points at the same arrays.
using NodeExtensions = std::vector<RowMatX3d>;

struct ActivationData {
  Eigen::VectorXi targeted_tets;        ///< #M targeted tet indices: every tet (fat and muscle layer)
  std::vector<RowMatX6d> log_stretch;   ///< 52 entries, each #M by 6
  std::shared_ptr<const NodeExtensions> node_extension;  ///< 52 entries, each #N by 3 (see above)
  std::string model_hash;               ///< content hash of the model inputs (cache key)
  double seconds = 0.0;                 ///< precompute wall time (0 when loaded from the cache)
  bool from_cache = false;
  int inverted_tets = 0;                ///< (tet, shape) pairs whose extension had det F <= 0 (target: rest shape)
  int clamped_stretches = 0;            ///< (tet, shape) pairs with a stretch clamped to the range
  int filled_pairs = 0;                 ///< inverted pairs given their neighbours' log-stretch (<= inverted_tets)
  double max_log_stretch = 0.0;         ///< max Frobenius norm of log S over all tets and shapes

  /// Activation of targeted tet m (index into targeted_tets): exp(sum_i w_i log S_im).
  Eigen::Matrix3d blend(Eigen::Index m, const std::array<double, 52>& weights) const;
  /// sum_i w_i u_i (#N by 3): the extension of the linear rig's skin motion for the weights.
  RowMatX3d blend_extensions(const std::array<double, 52>& weights) const;
  Json to_json() const;
};

/// Harmonic extension of skin displacements into the tet volume (step 1 above).
///   skin_disp   K entries, each #S by 3 (skin vertex displacements)
///   skull_disp  K entries, each #N by 3 (used on non-free nodes only)
///   skull       Dirichlet classes (nullptr: the model's node_class)
///   returns     K entries, each #N by 3 node displacements
std::vector<RowMatX3d> extend_skin_displacements(const lhm::HeadModel& model,
                                                 const std::vector<RowMatX3d>& skin_disp,
                                                 const std::vector<RowMatX3d>& skull_disp,
                                                 const ActivationOptions& options = {},
                                                 const SkullConstraints* skull = nullptr);

/// Steps 1-2 for the model's 52 blendshapes (PETSC_COMM_SELF: every rank computes its own copy).
/// `skull`: the FEM's skull constraints (nullptr: build_skull_constraints with default options).
ActivationData compute_activation(const lhm::HeadModel& model, const ActivationOptions& options = {},
                                  const SkullConstraints* skull = nullptr);

/// `options` with the skin weights of the PETSc options `-softdeca_activation_skin_weight`,
/// `-softdeca_activation_jaw_skin_weight` where given (> 0, else an input error).
ActivationOptions activation_options_from_petsc(const ActivationOptions& options = {});

/// Hex content hash of what the activation depends on (tets, labels, embedding, blendshapes, jaw,
/// skull constraints, the skin weights of activation_options_from_petsc() where not the defaults, template and
/// activation versions).
std::string activation_model_hash(const lhm::HeadModel& model, const SkullConstraints& skull);

void save_activation(const ActivationData& data, const std::filesystem::path& file);
/// Loads `file` if it exists and its hash equals `hash`; otherwise std::nullopt.
std::optional<ActivationData> load_activation(const std::filesystem::path& file, const std::string& hash);

/// Cached activation: `cache_file` (e.g. DIR/activation.h5) when fresh, else computed and
/// written there (when cache_file is non-empty).
ActivationData load_or_compute_activation(const lhm::HeadModel& model,
                                          const std::filesystem::path& cache_file,
                                          const ActivationOptions& options = {},
                                          const SkullConstraints* skull = nullptr);

/// The node extensions of the activation data alive in this process for the model with content
/// hash `model_hash` (activation_model_hash), or nullptr. Every ActivationData computed or loaded
/// registers its extensions here (a weak reference: they live as long as some ActivationData
/// holds them, e.g. the "muscles" effect's), so the head solver reaches them without a copy and
/// without knowing the effect.
std::shared_ptr<const NodeExtensions> find_node_extensions(const std::string& model_hash);

/// Process-wide default cache file for HeadSimulator (empty: no cache). The simulate command sets
/// it to HEAD_DIR/activation.h5 for a head folder; the sweep may set it per identity.
void set_activation_cache_file(const std::filesystem::path& file);
const std::filesystem::path& activation_cache_file();

}  // namespace softdeca::fem
