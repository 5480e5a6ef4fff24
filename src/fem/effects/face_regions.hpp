#pragma once
// Face regions of a head (used by the effects "local-materials" and "weight-change"): a label per
// skin vertex from the template's landmarks, and per tet the label of the skin vertex nearest its
// centroid. Rule (docs/fem-head.md, "Face regions"), axes as the template (+X subject's left,
// +Y up, +Z forward), J = mean of the landmarks jaw_angle_L/R, M = menton:
//   neck    y < M.y, or y < J.y and z < J.z   (below the chin, or below and behind the jaw angles)
//   scalp   z < J.z otherwise                 (behind the jaw angles: back and sides of the head)
//   else    the region of the nearest anchor landmark:
//     forehead: forehead                      temples: temple_L/R
//     brows: glabella, brow_inner_L/R, brow_outer_L/R
//     eyelids: upper_lid_L/R, lower_lid_L/R, eye_centre_L/R
//     nose: nasion, rhinion, nose_tip, subnasale, nostril_L/R
//     cheek_left: cheek_L, zygion_L           cheek_right: cheek_R, zygion_R
//     lips: upper_lip, lower_lip, mouth_corner_L/R
//     chin: chin, menton                      jaw: jaw_angle_L/R
#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// The region names, in label order (label = index).
const std::vector<std::string>& face_region_names();
/// Label of `name`; InputError(file, field, "unknown face region ... (known: ...)") otherwise.
int face_region_index(const std::string& name, const std::string& file, const std::string& field);

struct FaceRegions {
  Eigen::VectorXi skin;        ///< #S label per skin vertex
  Eigen::VectorXi tet;         ///< #T label per tet (of tet_skin_vertex)
  Eigen::VectorXi tet_skin_vertex;  ///< #T skin vertex nearest the tet's centroid
  /// Counts of skin vertices and tets per region, {"forehead": {"skin_vertices": n, "tets": m}, ...}.
  Json to_json() const;
};

/// The regions of `head`; InputError("model", "landmarks", ...) when an anchor landmark is missing.
FaceRegions face_regions(const lhm::HeadModel& head);

/// Centroids of the tets of `mesh`: #T by 3.
RowMatX3d tet_centroids(const TetMesh& mesh);

/// For each row of Q (#Q by 3), the index of the nearest row of P (#P by 3, non-empty), by a CGAL
/// kd-tree (Orthogonal_k_neighbor_search).
Eigen::VectorXi nearest_rows(const RowMatX3d& P, const RowMatX3d& Q);

}  // namespace softdeca::fem
