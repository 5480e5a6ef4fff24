#pragma once
// The FEM's Dirichlet set on the skull wrap (DESIGN.md §4), built from the model's node classes
// (lhm::TetLayers::node_class, i.e. skull_wrap_part) and geometry.
//
// Why not simply "cranium fixed, mandible rigid": the skull wrap bridges the upper and lower
// teeth and lips at the mouth, so a hard cranium/mandible seam tears the tets across it apart when
// the jaw rotates (jawOpen = 1 is 20 degrees): the demo scene ended with 48 inverted tets. Instead
//   1. seam blend: every skull-wrap node follows a share t of the jaw motion, t = smoothstep of its
//      signed distance to the seam over a band of half width seam_band, in skull-wrap edges:
//      seam_metric "wrap_edges" (default): k = rings (edges along the wrap, breadth-first) to the
//      nearest node of the other bone, s = +(k - 1/2) on mandible nodes, -(k - 1/2) on cranium nodes,
//      t = smoothstep((s + B) / (2 B)), B = max(seam_band, seam_width / h) with h the mean skull-wrap
//      edge length: at least seam_band rings (bounds t's step per wrap edge, the mesh side) and at least
//      seam_width mm (bounds the share's slope in mm, the jaw's side: the chin rotates far from the
//      condyle, and a band fixed in edges halves in mm at each level; 6 rings at L4 held, the same 6
//      at L5 inverted 69 tets under the chin, docs/stability.md); "euclidean" (before): k = d / h with d the
//      straight distance to the nearest node of the other bone and h the mean skull-wrap edge length.
//      t = 1 on the mandible far from the seam, 0 on the cranium far from it; the prescribed
//      position is the jaw motion of weights t*w. Why rings: under the chin the wrap folds into the
//      floor of the mouth with edges of 20-50 mm (level 5), and a straight-distance band puts the
//      whole blend on one such edge (t 0.38 -> 0.97 across it; the tets there are slivers, and
//      jawOpen = 1 inverted 201 of them at L5-K1). Counted in rings, t changes by at most
//      1.5 / (2 B) per wrap edge however long the edge (docs/stability.md).
//      On a model cut along the lip line (lhm/mouth_cut.hpp, TetLayers::lip_side) the distances are
//      not measured across the cut: a node of one lip's side does not see the other side's nodes
//      (the rings follow tet edges, which do not cross the cut).
//   2. unsupported nodes: skull-wrap nodes farther than max_bone_distance (mm) from every skull
//      vertex (the wrap spanning the mouth gap, not on bone) become free nodes (kFreeNode).
//   3. the lips' drum: skull-wrap nodes closer than lip_release (mm) to the lip line (the skin's
//      mouth corners through the stomion, from the model's landmarks) become free nodes. The wrap
//      there lies under the mouth slit and the vestibule, 0.5-3 mm below the lining of the lips,
//      which slide over the teeth rather than being held by them; clamped, those nodes held the
//      deep lip skin and the mouth corners still (mouthSmileLeft at L4-K2, FEM skin without the
//      detail layer: 41 % of the rig's motion clamped, 64 % released with lip_release = 22;
//      jawOpen 86 % -> 92 %). 18 mm by default since physics version 7 (22 in versions 5-6: the
//      outer ring 18-22 mm sank into the wrap as the jaw opened and the demo frame's skin lost more
//      volume than the rig, docs/fem-head.md "Isochoric targets"; with volumetric muscle
//      targets; with the former isochoric muscle targets and the skin detail layer the output
//      smile got worse, 0.69 -> 0.65); it also removes the inverted tets in front of the mandible
//      at L5-K1 jawOpen = 1 (docs/fem-head.md, "Seam"). Freed nodes (2, 3) leave the cranium/mandible sets before the
//      seam blend of 1 is measured.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// How the seam blend measures a wrap node's distance to the seam (skull_constraints.hpp, item 1).
enum class SeamMetric { kWrapEdges, kEuclidean };
const char* seam_metric_name(SeamMetric m);  ///< "wrap_edges", "euclidean"

struct SkullConstraintOptions {
  SeamMetric seam_metric = SeamMetric::kWrapEdges;  ///< rings along the wrap (default) or straight distance / h
  double seam_band = 6.0;          ///< half width of the seam blend, in skull-wrap edges as seam_metric counts them (>= 0; seam_band = seam_width = 0: hard seam; 4 until issue 9 inverted 6 tets at jawOpen = 1, L4-K2; 6 with rings: L4-K2 valid, L5-K1 69 inverted, docs/stability.md)
  double seam_width = 60.0;        ///< mm; the band is at least seam_width / h edges (0: off; 60 since physics version 5: L5-K1 jawOpen = 1 valid with lip_release 22; 45 left 2 inverted tets under the chin; 60 = 7.8 edges at L4's h = 7.65 mm, 15.5 at L5)
  double max_bone_distance = 0.0;  ///< mm; wrap nodes farther from every skull vertex are freed (0: off)
  /// mm; wrap nodes closer to the lip line are freed (0: off; needs the landmarks mouth_corner_L/R,
  /// upper_lip, lower_lip). Unset: kDefaultLipRelease, except with an effect that holds_lip_drum()
  /// (contact), where the HeadSolver holds the drum (0): pressed lips with a free drum under them did not converge
  /// (mouthClose at L3-K1: no solution after 150 s, DIVERGED_LINEAR_SOLVE and DIVERGED_MAX_IT,
  /// against 20 Newton its in 7.4 s held). A value given in a scene is used as given.
  std::optional<double> lip_release;
};

/// The lips' drum release of a closed mouth (mm; 22 in physics versions 5-6, 18 since 7: the
/// outer ring held keeps the demo frame's skin volume, docs/fem-head.md).
inline constexpr double kDefaultLipRelease = 18.0;

/// The release of an unset lip_release: the PETSc option -softdeca_lip_release MM where given
/// (>= 0, finite, else an InputError naming it; read only once PETSc is initialised), else
/// kDefaultLipRelease. Result-changing (physics_options.cpp): it sets where the drum is held
/// (docs/fem-head.md, "Isochoric targets: volume against the rig").
double default_lip_release();

/// The release in mm that `o` asks for: its lip_release, or default_lip_release() when unset.
inline double lip_release_mm(const SkullConstraintOptions& o) {
  return o.lip_release ? *o.lip_release : default_lip_release();
}

struct SkullConstraints {
  Eigen::VectorXi node_class;    ///< #N effective NodeClass (kFreeNode, kCraniumNode, kMandibleNode)
  Eigen::VectorXd jaw_fraction;  ///< #N share t in [0, 1] of the jaw motion (0 on free and fixed nodes)
  double edge_length = 0.0;      ///< mean skull-wrap edge length h (mm)
  double seam_band = 0.0;        ///< the band used, B = max(seam_band, seam_width / h) (edges)
  int freed_nodes = 0;           ///< wrap nodes made free (far from bone)
  int lip_released_nodes = 0;    ///< wrap nodes made free under the lips (lip_release)
  int blended_nodes = 0;         ///< wrap nodes with 0 < t < 1
  double max_edge_share_step = 0.0;  ///< largest |t_a - t_b| over a skull-wrap edge (tet edge between two wrap nodes)
  std::string seam_metric;       ///< seam_metric_name of the options used
  Json to_json() const;
};

/// Throws InputError(source, "seam_band" / "seam_width" / "max_bone_distance" / "lip_release") on negative or
/// non-finite options.
SkullConstraints build_skull_constraints(const lhm::HeadModel& model, const SkullConstraintOptions& options = {},
                                         const std::string& source = "skull");

/// Node displacements (#N by 3) of the constrained nodes for the jaw weights scaled by `scale`:
/// node n moves by jaw_motion(weights, scale * t_n); zero rows on free and fixed nodes.
RowMatX3d skull_displacements(const lhm::HeadModel& model, const SkullConstraints& c,
                              const std::array<double, 52>& weights, double scale = 1.0);

}  // namespace softdeca::fem
