#pragma once
// Training data read from sweep results files (docs/results-format.md): the usable rows
// (status == 1 and stats valid == 1) and every identity's rig (neutral skin and 52 deltas).
// Torch-free.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace softdeca::train {

using MatXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// One identity of the data set, keyed by its name in /meta/identity_names.
struct IdentityData {
  std::string name;
  Eigen::VectorXf neutral;  ///< 3V neutral skin (mm), vertex-major xyz
  MatXf deltas;             ///< 52 by 3V blendshape offsets (mm)
  std::string source;       ///< "/identities" or how it was reconstructed
};

/// The usable rows of one or more results files of one template topology.
///   n = usable rows, V = vertices, P = material parameters
struct Dataset {
  std::vector<std::string> files;
  int num_vertices = 0;                  ///< V
  long long physics_version = 0;         ///< /meta/physics_version of every file (0: absent)
  std::string physics_options;           ///< /meta/physics_options of every file ("": none, or absent)
  long long template_version = 0;        ///< /meta/template_version of every file (0: absent)
  MatX3i faces;                          ///< F by 3 skin triangles
  std::vector<std::string> blendshape_names;  ///< 52
  std::vector<std::string> param_names;       ///< P
  std::vector<IdentityData> identities;  ///< every identity that has a usable row
  MatXd materials;                       ///< M by P distinct material parameter rows (first-seen order)
  /// The sweeps' fixed per-vertex material maps (/meta/local_material_maps, [local_materials]
  /// map_file): V values each, empty where the files have none. Every row ran with them (their
  /// per-row exponent and the region multipliers are columns of `materials`:
  /// local_materials.map_scale, local_materials.youngs.REGION), so every file must carry the same.
  std::vector<double> youngs_map, strength_map;
  std::string map_file;  ///< the maps' file name as stored ("" = none)

  MatXd weights;                 ///< n by 52
  std::vector<int> identity;     ///< n: index into identities
  std::vector<int> material;     ///< n: index into rows of materials
  MatXf positions;               ///< n by 3V FEM skin (mm)
  MatXf linear;                  ///< n by 3V linear rig for the same weights (mm)
  std::vector<std::string> row_file;  ///< n: file of the row
  std::vector<long long> row_index;   ///< n: row in that file

  long long rows_in_files = 0;   ///< all rows of all files
  long long rows_not_done = 0;   ///< status != 1
  long long rows_not_valid = 0;  ///< done, but stats valid != 1

  long long rows() const { return static_cast<long long>(identity.size()); }
  int vertices3() const { return 3 * num_vertices; }
};

/// Reads every file (InputError naming the file and field on anything missing or inconsistent:
/// different V, faces, blendshape or parameter names across files; no usable row at all).
/// Identity rigs come from /identities (format_version 2) where written (status 1); otherwise the neutral
/// is /samples/linear of a row with all-zero weights and the deltas the minimum-norm solution
/// of linear - neutral = W D over the identity's rows (exact for those weights only).
Dataset load_results(const std::vector<std::string>& files);

}  // namespace softdeca::train
