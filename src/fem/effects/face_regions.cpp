// Face regions from landmarks (rule: face_regions.hpp) and nearest-point queries (CGAL kd-tree).
#include "fem/effects/face_regions.hpp"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <boost/iterator/counting_iterator.hpp>
#include <limits>

#include "core/error.hpp"

namespace softdeca::fem {

namespace {

enum : int { kNeck = 10, kScalp = 11 };

/// Anchor landmarks per region label (labels 0..9; neck and scalp come from the height rules).
const std::vector<std::pair<int, std::vector<const char*>>>& anchors() {
  static const std::vector<std::pair<int, std::vector<const char*>>> a = {
      {0, {"forehead"}},
      {1, {"temple_L", "temple_R"}},
      {2, {"glabella", "brow_inner_L", "brow_inner_R", "brow_outer_L", "brow_outer_R"}},
      {3, {"upper_lid_L", "upper_lid_R", "lower_lid_L", "lower_lid_R", "eye_centre_L", "eye_centre_R"}},
      {4, {"nasion", "rhinion", "nose_tip", "subnasale", "nostril_L", "nostril_R"}},
      {5, {"cheek_L", "zygion_L"}},
      {6, {"cheek_R", "zygion_R"}},
      {7, {"upper_lip", "lower_lip", "mouth_corner_L", "mouth_corner_R"}},
      {8, {"chin", "menton"}},
      {9, {"jaw_angle_L", "jaw_angle_R"}},
  };
  return a;
}

Eigen::Vector3d landmark_position(const lhm::HeadModel& h, const std::string& name) {
  for (const lhm::Landmark& l : h.landmarks)
    if (l.name == name) {
      if (l.skin_vertex < 0 || l.skin_vertex >= h.skin.num_vertices()) break;
      return h.skin.V.row(l.skin_vertex).transpose();
    }
  throw InputError("model", "landmarks",
                   "face regions need the landmark '" + name + "' on the skin (template or fitted heads have it)");
}

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using PointMap = CGAL::Pointer_property_map<Point>::type;
using Traits = CGAL::Search_traits_adapter<std::size_t, PointMap, CGAL::Search_traits_3<Kernel>>;
using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;

}  // namespace

const std::vector<std::string>& face_region_names() {
  static const std::vector<std::string> names = {"forehead", "temples",     "brows", "eyelids", "nose", "cheek_left",
                                                 "cheek_right", "lips", "chin",  "jaw",     "neck", "scalp"};
  return names;
}

int face_region_index(const std::string& name, const std::string& file, const std::string& field) {
  const auto& n = face_region_names();
  for (std::size_t i = 0; i < n.size(); ++i)
    if (n[i] == name) return static_cast<int>(i);
  std::string known;
  for (const auto& k : n) known += (known.empty() ? "" : ", ") + k;
  throw InputError(file, field, "unknown face region '" + name + "' (known: " + known + ")");
}

RowMatX3d tet_centroids(const TetMesh& m) {
  RowMatX3d c = RowMatX3d::Zero(m.num_tets(), 3);
  for (int e = 0; e < m.num_tets(); ++e)
    for (int a = 0; a < 4; ++a) c.row(e) += 0.25 * m.V.row(m.T(e, a));
  return c;
}

Eigen::VectorXi nearest_rows(const RowMatX3d& P, const RowMatX3d& Q) {
  std::vector<Point> points(static_cast<std::size_t>(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i) points[i] = Point(P(i, 0), P(i, 1), P(i, 2));
  const PointMap pmap = CGAL::make_property_map(points);
  Search::Tree tree(boost::counting_iterator<std::size_t>(0), boost::counting_iterator<std::size_t>(points.size()),
                    Search::Tree::Splitter(), Traits(pmap));
  const Search::Distance distance(pmap);
  Eigen::VectorXi nearest(Q.rows());
  for (Eigen::Index q = 0; q < Q.rows(); ++q) {
    const Search search(tree, Point(Q(q, 0), Q(q, 1), Q(q, 2)), 1, 0, true, distance);
    nearest[q] = static_cast<int>(search.begin()->first);
  }
  return nearest;
}

FaceRegions face_regions(const lhm::HeadModel& h) {
  // Anchors: every landmark named in anchors(), with its region label.
  std::vector<Eigen::Vector3d> at;
  std::vector<int> label;
  for (const auto& [region, names] : anchors())
    for (const char* n : names) {
      at.push_back(landmark_position(h, n));
      label.push_back(region);
    }
  const Eigen::Vector3d jaw = 0.5 * (landmark_position(h, "jaw_angle_L") + landmark_position(h, "jaw_angle_R"));
  const double menton_y = landmark_position(h, "menton").y();
  auto classify = [&](const Eigen::Vector3d& p) {
    if (p.y() < menton_y || (p.y() < jaw.y() && p.z() < jaw.z())) return static_cast<int>(kNeck);
    if (p.z() < jaw.z()) return static_cast<int>(kScalp);
    int best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < at.size(); ++i) {
      const double d = (p - at[i]).squaredNorm();
      if (d < best_d) best_d = d, best = label[i];
    }
    return best;
  };
  FaceRegions r;
  const int S = h.skin.num_vertices();
  r.skin.resize(S);
  for (int v = 0; v < S; ++v) r.skin[v] = classify(h.skin.V.row(v).transpose());
  r.tet_skin_vertex = nearest_rows(h.skin.V, tet_centroids(h.tets.mesh));
  r.tet.resize(r.tet_skin_vertex.size());
  for (Eigen::Index e = 0; e < r.tet.size(); ++e) r.tet[e] = r.skin[r.tet_skin_vertex[e]];
  return r;
}

Json FaceRegions::to_json() const {
  Json j = Json::object();
  const auto& n = face_region_names();
  for (std::size_t i = 0; i < n.size(); ++i)
    j[n[i]] = {{"skin_vertices", static_cast<long long>((skin.array() == static_cast<int>(i)).count())},
               {"tets", static_cast<long long>((tet.array() == static_cast<int>(i)).count())}};
  return j;
}

}  // namespace softdeca::fem
