// Tetrahedral layers between the wraps (DESIGN §3 "Tetrahedra"): shells interpolated between
// skull_wrap, muscle_wrap and skin_wrap (one shared triangulation), prisms between consecutive
// shells split conformingly into 3 tets, tissue and muscle labels, fibre directions.
#include "lhm/tet_layers.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_grid.hpp"

namespace softdeca::lhm {

// Conforming prism split (Dompierre, Labbe, Vallet, Camarero 1999, "How to subdivide pyramids,
// prisms and hexahedra into tetrahedra", IMR'99).
// Rule: every quadrilateral side face of a prism is cut by the diagonal that starts at the
// smallest global vertex index of that quad. The rule depends only on the quad's four indices,
// so the two prisms sharing a quad always cut it identically: the mesh is conforming.
// Derivation of the 3 tets: rotate/reflect the prism (permutations of kSymmetry, each mapping
// the prism onto itself with the orientation kept) so that the globally smallest index is at
// position 0. The two quads through vertex 0, (0,1,4,3) and (0,2,5,3), are then cut by 0-4 and
// 0-5. The third quad (1,2,5,4) is cut by 1-5 if min(I1, I5) < min(I2, I4), else by 2-4. The
// 3 rotations (min on the bottom) times the 2 diagonals of the third quad are the 6 cases:
//   1-5:  (0,1,2,5) (0,1,5,4) (0,4,5,3)        2-4:  (0,1,2,4) (0,4,2,5) (0,4,5,3)
// (the reflections bring a top minimum to the bottom). Each tet is positive on the unit right
// prism (all six determinants are +1), and the symmetries keep orientation, so for a valid
// prism (bottom counter-clockwise seen from the top, top above bottom) all three are positive.
// In build_tet_layers the top shell's indices exceed the bottom's, so only the first 3 rows
// ever occur there; split_prism handles all 6 for generality.
std::array<std::array<int, 4>, 3> split_prism(const std::array<int, 6>& p) {
  static constexpr int kSymmetry[6][6] = {{0, 1, 2, 3, 4, 5}, {1, 2, 0, 4, 5, 3},
                                          {2, 0, 1, 5, 3, 4}, {3, 5, 4, 0, 2, 1},
                                          {4, 3, 5, 1, 0, 2}, {5, 4, 3, 2, 1, 0}};
  const int k = static_cast<int>(std::min_element(p.begin(), p.end()) - p.begin());
  std::array<int, 6> q;
  for (int i = 0; i < 6; ++i) q[i] = p[kSymmetry[k][i]];
  if (std::min(q[1], q[5]) < std::min(q[2], q[4]))
    return {{{q[0], q[1], q[2], q[5]}, {q[0], q[1], q[5], q[4]}, {q[0], q[4], q[5], q[3]}}};
  return {{{q[0], q[1], q[2], q[4]}, {q[0], q[4], q[2], q[5]}, {q[0], q[4], q[5], q[3]}}};
}

Eigen::VectorXd tet_volumes(const TetMesh& mesh) {
  Eigen::VectorXd vol(mesh.num_tets());
  for (int t = 0; t < mesh.num_tets(); ++t)
    vol[t] = tet_signed_volume(mesh.V.row(mesh.T(t, 0)), mesh.V.row(mesh.T(t, 1)),
                               mesh.V.row(mesh.T(t, 2)), mesh.V.row(mesh.T(t, 3)));
  return vol;
}

// Mean ratio (Liu & Joe 1994): q = 12 (3|V|)^(2/3) / sum of the 6 squared edge lengths; q = 1
// for the regular tet, -> 0 for slivers/needles/caps; signed by V so inverted tets are < 0.
Eigen::VectorXd tet_mean_ratio(const TetMesh& mesh) {
  Eigen::VectorXd q(mesh.num_tets());
  for (int t = 0; t < mesh.num_tets(); ++t) {
    Eigen::Vector3d x[4];
    for (int i = 0; i < 4; ++i) x[i] = mesh.V.row(mesh.T(t, i));
    const double vol = tet_signed_volume(x[0], x[1], x[2], x[3]);
    double sum_sq = 0.0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) sum_sq += (x[i] - x[j]).squaredNorm();
    const double mag = sum_sq > 0 ? 12.0 * std::cbrt(9.0 * vol * vol) / sum_sq : 0.0;
    q[t] = vol >= 0 ? mag : -mag;
  }
  return q;
}

// Shell s of 2K+1: x = (1 - a) inner + a outer with a = s/K (skull->muscle) or (s-K)/K
// (muscle->skin): the wraps correspond vertex by vertex, so shells keep the triangulation.
RowMatX3d layered_shell_nodes(const RowMatX3d& skull_wrap, const RowMatX3d& muscle_wrap,
                              const RowMatX3d& skin_wrap, int layers) {
  const Eigen::Index nw = skull_wrap.rows();
  RowMatX3d X((2 * layers + 1) * nw, 3);
  for (int s = 0; s <= 2 * layers; ++s) {
    const bool inner = s <= layers;
    const RowMatX3d& a = inner ? skull_wrap : muscle_wrap;
    const RowMatX3d& b = inner ? muscle_wrap : skin_wrap;
    const double t = static_cast<double>(inner ? s : s - layers) / layers;
    X.middleRows(s * nw, nw) = (1.0 - t) * a + t * b;
  }
  return X;
}

namespace {

bool is_ring_muscle(const Muscle& m) {
  return m.group.rfind("orbicularis", 0) == 0 || m.name.rfind("orbicularis", 0) == 0;
}

// One muscle as the labelling sees it: its closed surface, its box, and its axis for resolving
// overlaps (the segment origin->insertion, or for ring muscles a circle fitted to its vertices
// by PCA: centre = mean, normal = direction of least variance, radius = mean in-plane distance).
struct MuscleShape {
  SurfaceQuery query;
  Eigen::AlignedBox3d box;
  bool ring = false;
  Eigen::Vector3d origin, insertion, centre, normal;
  double radius = 0.0;

  explicit MuscleShape(const TriMesh& surface, const Muscle& m)
      : query(surface), origin(m.origin), insertion(m.insertion) {
    for (int v = 0; v < surface.num_vertices(); ++v) box.extend(surface.V.row(v).transpose());
    ring = is_ring_muscle(m);
    centre = surface.V.colwise().mean().transpose();
    if (ring) {
      const RowMatX3d D = surface.V.rowwise() - centre.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(D.transpose() * D);
      normal = eig.eigenvectors().col(0);  // eigenvalues ascending: least variance first
      double r = 0.0;
      for (int v = 0; v < D.rows(); ++v) {
        const Eigen::Vector3d d = D.row(v).transpose();
        r += (d - d.dot(normal) * normal).norm();
      }
      radius = r / std::max<Eigen::Index>(1, D.rows());
    }
  }

  /// Distance from p to the muscle's axis (segment or ring circle).
  double axis_distance(const Eigen::Vector3d& p) const {
    if (ring) {
      const Eigen::Vector3d d = p - centre;
      const double h = d.dot(normal);
      const double rho = (d - h * normal).norm();
      return std::hypot(rho - radius, h);
    }
    const Eigen::Vector3d ab = insertion - origin;
    const double t = std::clamp((p - origin).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    return (p - (origin + t * ab)).norm();
  }

  /// Unit fibre direction at p: origin->insertion; for ring muscles the tangent of the ring
  /// (muscle_fibre_direction: the sweep's tangent at the cross-section nearest p).
  Eigen::Vector3d fibre(const HeadModel& model, int index, const Eigen::Vector3d& p) const {
    if (ring) return muscle_fibre_direction(model, index, p);
    return (insertion - origin).normalized();
  }
};

TriMesh muscle_surface(const HeadModel& model, const Muscle& m) {
  const TriMesh& all = model.muscles;
  std::vector<int> remap(all.num_vertices(), -1);
  TriMesh out;
  out.F.resize(m.num_faces, 3);
  std::vector<int> used;
  for (int f = 0; f < m.num_faces; ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = all.F(m.first_face + f, k);
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(used.size());
        used.push_back(v);
      }
      out.F(f, k) = remap[v];
    }
  out.V.resize(static_cast<Eigen::Index>(used.size()), 3);
  for (std::size_t i = 0; i < used.size(); ++i) out.V.row(i) = all.V.row(used[i]);
  return out;
}

void check_inputs(const HeadModel& model, int layers) {
  if (layers < 1) throw std::invalid_argument("build_tet_layers: layers must be >= 1");
  const int nw = model.skull_wrap.num_vertices();
  auto same = [&](const TriMesh& w, const char* name) {
    if (w.num_vertices() != nw || w.F != model.skull_wrap.F)
      throw std::invalid_argument(std::string("build_tet_layers: ") + name +
                                  " does not share the skull wrap's triangulation");
  };
  same(model.muscle_wrap, "muscle_wrap");
  same(model.skin_wrap, "skin_wrap");
  if (model.skull_wrap_part.size() != nw)
    throw std::invalid_argument("build_tet_layers: skull_wrap_part needs one entry per wrap vertex");
  for (const Muscle& m : model.muscle_table)
    if (m.first_face < 0 || m.num_faces <= 0 || m.first_face + m.num_faces > model.muscles.num_faces())
      throw std::invalid_argument("build_tet_layers: face range of muscle " + m.name + " out of range");
}

// Muscle label and fibre of each tet: the muscle whose closed surface contains the centroid
// (box test first, then CGAL side-of-mesh); among overlapping muscles the one whose axis is
// nearest. Only muscle-layer tets are tested: build_wraps puts every muscle inside muscle_wrap.
// Fallback for a muscle thinner than the tets (no centroid inside it, e.g. risorius at level 4):
// it gets the still unlabelled muscle-layer tets that contain one of its surface vertices, so
// that every muscle can be actuated.
void label_muscles(const HeadModel& model, TetLayers& tets) {
  const int nt = tets.mesh.num_tets();
  tets.muscle = Eigen::VectorXi::Constant(nt, -1);
  tets.fibre = RowMatX3d::Zero(nt, 3);
  std::vector<MuscleShape> shapes;
  shapes.reserve(model.muscle_table.size());
  for (const Muscle& m : model.muscle_table) shapes.emplace_back(muscle_surface(model, m), m);
  std::vector<double> best(nt, std::numeric_limits<double>::infinity());
  for (int t = 0; t < nt; ++t) {
    if (tets.region[t] != kMuscleLayer) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) c += tets.mesh.V.row(tets.mesh.T(t, i)).transpose();
    c /= 4.0;
    for (std::size_t m = 0; m < shapes.size(); ++m) {
      const MuscleShape& s = shapes[m];
      if (!s.box.contains(c) || !s.query.inside(c)) continue;
      const double d = s.axis_distance(c);
      if (d < best[t]) {
        best[t] = d;
        tets.muscle[t] = static_cast<int>(m);
        tets.fibre.row(t) = s.fibre(model, static_cast<int>(m), c).transpose();
      }
    }
  }

  std::vector<int> count(shapes.size(), 0);
  for (int t = 0; t < nt; ++t)
    if (tets.muscle[t] >= 0) ++count[tets.muscle[t]];
  std::optional<TetGrid> grid;
  for (std::size_t m = 0; m < shapes.size(); ++m) {
    if (count[m] > 0) continue;
    if (!grid) grid.emplace(tets.mesh);
    const TriMesh surface = muscle_surface(model, model.muscle_table[m]);
    for (int v = 0; v < surface.num_vertices(); ++v) {
      const auto hit = grid->locate(surface.V.row(v).transpose(), 1e-12);
      if (!hit || tets.region[hit->first] != kMuscleLayer || tets.muscle[hit->first] >= 0) continue;
      const int t = hit->first;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int i = 0; i < 4; ++i) c += tets.mesh.V.row(tets.mesh.T(t, i)).transpose();
      tets.muscle[t] = static_cast<int>(m);
      tets.fibre.row(t) = shapes[m].fibre(model, static_cast<int>(m), c / 4.0).transpose();
      ++count[m];
    }
    if (count[m] == 0) log::warn("tets: muscle %s lies in no muscle-layer tet", model.muscle_table[m].name.c_str());
  }
}

}  // namespace

void build_tet_layers(HeadModel& model, int layers) {
  check_inputs(model, layers);
  const TriMesh& W = model.skull_wrap;
  const int nw = W.num_vertices(), nf = W.num_faces();
  TetLayers& out = model.tets;
  out = TetLayers{};
  out.layers_per_tissue = layers;
  out.mesh.V = layered_shell_nodes(model.skull_wrap.V, model.muscle_wrap.V, model.skin_wrap.V, layers);

  const int shells = 2 * layers;  // prism layers
  const int nt = 3 * nf * shells;
  out.mesh.T.resize(nt, 4);
  out.region.resize(nt);
  out.layer.resize(nt);
  int t = 0;
  for (int s = 0; s < shells; ++s)
    for (int f = 0; f < nf; ++f) {
      const int lo = s * nw, hi = (s + 1) * nw;
      const std::array<int, 6> prism = {lo + W.F(f, 0), lo + W.F(f, 1), lo + W.F(f, 2),
                                        hi + W.F(f, 0), hi + W.F(f, 1), hi + W.F(f, 2)};
      for (const auto& tet : split_prism(prism)) {
        for (int i = 0; i < 4; ++i) out.mesh.T(t, i) = tet[i];
        out.region[t] = s < layers ? kMuscleLayer : kFat;
        out.layer[t] = s;
        ++t;
      }
    }

  const Eigen::VectorXd vol = tet_volumes(out.mesh);
  for (int i = 0; i < nt; ++i)
    if (!(vol[i] > 0.0)) {
      std::ostringstream msg;
      msg << "build_tet_layers: tet " << i << " (layer " << out.layer[i] << ", wrap face "
          << (i / 3) % nf << ") has non-positive volume " << vol[i]
          << " mm^3: the wraps are not nested or not star-shaped along their correspondence";
      throw NumericalError(msg.str());
    }

  out.node_class = Eigen::VectorXi::Constant(out.mesh.num_nodes(), kFreeNode);
  for (int v = 0; v < nw; ++v)
    out.node_class[v] = model.skull_wrap_part[v] == kMandible ? kMandibleNode : kCraniumNode;

  label_muscles(model, out);
  log::info("tets: %d nodes, %d tets (%d layers per tissue)", out.mesh.num_nodes(), nt, layers);
}

}  // namespace softdeca::lhm
