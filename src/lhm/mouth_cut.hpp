#pragma once
// An open mouth (issue 9, item 5): the tet layers cut along the lip line, so that the upper and
// the lower lip lie in different tets.
//
// The wraps close over the mouth slit, so without the cut every tet column across the slit is
// shared by both lips, down to a skull-wrap "drum" under the slit. The cut:
//   1. Lip frame from the skin landmarks mouth_corner_R, mouth_corner_L, upper_lip, lower_lip:
//      stomion m = (upper_lip + lower_lip) / 2, e_x = unit(L - R), e_y = the unit part of
//      upper_lip - lower_lip orthogonal to e_x, e_z = e_x x e_y (out of the face). A point p has
//      xi = (p - m).e_x, eta = (p - m).e_y, zeta = (p - m).e_z; the lip line is the polyline
//      R -> m -> L, in the frame eta_line(xi) (piecewise linear over xi_R < xi < xi_L).
//   2. The mouth region: points with xi_R < xi < xi_L, |eta - eta_line(xi)| < h and zeta > -d,
//      h = |upper_lip - lower_lip| (lip height), d = |L - R| (mouth width): in front of the teeth
//      and far from the nape. A skin vertex in the region is on the upper side (eta > eta_line)
//      or the lower side. A tet takes the side of most of the region's skin vertices embedded in
//      it, and a tet hosting none that of its centroid (0 outside the region). The cut surface is
//      the set of faces between an upper and a lower tet: the surface eta = eta_line(xi) from the
//      skin wrap through the slit and vestibule to the skull wrap, staircased along tet faces and
//      following the skin's slit. Only the largest face-connected piece of each side is kept.
//   3. Node split: around every node, the incident tets joined through faces that are not cut
//      faces form the node's components; every component beyond the first gets its own copy of
//      the node (position and node class copied). Nodes whose upper and lower tets still meet
//      through unclassified tets (beyond the mouth corners) form one component and stay shared:
//      the cut's boundary at the corners stays attached. A cut face whose three nodes all stay
//      shared cannot open; its tet hosting fewer skin vertices leaves the region and the split is
//      redone. Skull-wrap nodes that were split take the class of their side: the copy (or
//      original) whose tets are all lower-lip tets follows the mandible (kMandibleNode), one
//      whose tets are all upper-lip tets the cranium (kCraniumNode); the closed model classed
//      both by the nearest bone, so the drum under the slit held the lower lip to the cranium
//      (or the upper to the mandible) on one side of the cut. TetLayers::lip_side records the
//      side of every node (the skull constraints' seam blend does not measure across the cut).
//   4. Embedding on the own side: a skin vertex of one side embedded in a tet that is not of its
//      side is re-embedded in the tet of its side nearest to it (largest minimum barycentric
//      coordinate; clamped to >= 0 and renormalised when outside every one), its distance
//      recorded. So the two lips' skin embeds in disjoint tet sets.
// The mesh geometry does not change (every tet keeps its volume and shape); only the node
// indices of the tets on the copies' side do. Without the four landmarks the model is left as it
// is (applied = false, with the reason).
#include <Eigen/Core>
#include <string>

#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::lhm {

struct MouthCut {
  bool applied = false;
  std::string note;              ///< why the cut was not applied (empty when applied)
  int upper_tets = 0;            ///< tets on the upper-lip side of the cut
  int lower_tets = 0;            ///< tets on the lower-lip side
  int cut_faces = 0;             ///< faces between an upper and a lower tet (now two faces each)
  int duplicated_nodes = 0;      ///< node copies added
  int upper_skin_vertices = 0;   ///< skin vertices of the mouth region above the lip line
  int lower_skin_vertices = 0;   ///< below it
  int reclassified_wrap_nodes = 0;  ///< split skull-wrap nodes whose class changed to their side's bone
  int reembedded_vertices = 0;   ///< skin vertices moved into a tet of their own side
  double max_reembed_distance = 0.0;  ///< mm, the largest distance of a re-embedded vertex to its tet
  Eigen::VectorXi tet_side;      ///< #T: +1 upper, -1 lower, 0 outside the mouth region
  Eigen::VectorXi skin_side;     ///< #S: likewise for the skin vertices
  Json to_json() const;
};

/// Cuts model.tets along the lip line and re-embeds the skin (see above); sets
/// model.tets.lip_side. Throws std::invalid_argument on a model without tets or embedding.
MouthCut cut_mouth(HeadModel& model);

/// Options of a model that are applied after it is built, fitted or loaded (models on disk stay
/// closed; docs/fem-head.md, "The open mouth"). Every path that solves a head takes them: head
/// scenes ([head] mouth_cut), sweep specs ([resolution] mouth_cut), `softdeca bench solve
/// --mouth-cut`, `softdeca study ... --mouth-cut`.
struct ModelOptions {
  bool mouth_cut = false;  ///< cut_mouth() on load
};

/// Applies `options` to a closed model, deterministically (the same model and options give the
/// same mesh bit for bit). Returns what was applied ({"mouth_cut": MouthCut::to_json()}, an empty
/// object when nothing). Throws std::invalid_argument on a model that is already cut.
Json apply_model_options(HeadModel& model, const ModelOptions& options);

}  // namespace softdeca::lhm
