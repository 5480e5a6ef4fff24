#pragma once
// Building blocks of the tetrahedral layers (tet_layers.cpp): the conforming prism split and
// per-tet measures, exposed for checks, output and tests. No CGAL here.
#include <array>

#include "core/mesh.hpp"

namespace softdeca::lhm {

/// The three tets of the prism with bottom triangle (p[0], p[1], p[2]) and top triangle
/// (p[3], p[4], p[5]), p[i + 3] above p[i], bottom counter-clockwise seen from the top side.
/// p holds global node indices; the split follows Dompierre et al. (1999): every quad side face
/// is cut by the diagonal through its smallest global index, so two prisms sharing a quad cut it
/// the same way. Each returned tet is positively oriented for a non-degenerate prism.
std::array<std::array<int, 4>, 3> split_prism(const std::array<int, 6>& p);

/// Signed tet volumes (mm^3).   returns #T
Eigen::VectorXd tet_volumes(const TetMesh& mesh);

/// Mean-ratio quality per tet, in [0, 1] (1: regular tet, 0: degenerate; negative when
/// inverted):  q = 12 (3 |V|)^(2/3) sign(V) / sum_{i<j} |x_i - x_j|^2.   returns #T
Eigen::VectorXd tet_mean_ratio(const TetMesh& mesh);

/// Nodes of the layered shells: shell s in 0..2K (K = layers) is skull_wrap for s = 0,
/// muscle_wrap for s = K, skin_wrap for s = 2K and linear interpolation in between.
/// Node of wrap vertex v on shell s: s * #W + v.   returns (2K + 1) #W by 3
RowMatX3d layered_shell_nodes(const RowMatX3d& skull_wrap, const RowMatX3d& muscle_wrap,
                              const RowMatX3d& skin_wrap, int layers);

}  // namespace softdeca::lhm
