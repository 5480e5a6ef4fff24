#include "fem/skull_constraints.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "fem/jaw.hpp"
#include "fem/petsc_util.hpp"

namespace softdeca::fem {

double default_lip_release() {
  PetscBool initialized = PETSC_FALSE;
  SOFTDECA_PETSC(PetscInitialized(&initialized));
  if (!initialized) return kDefaultLipRelease;
  PetscReal mm = kDefaultLipRelease;
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, "-softdeca_lip_release", &mm, &set));
  if (set && !(mm >= 0.0 && std::isfinite(mm)))
    throw InputError("options", "-softdeca_lip_release", "expected a finite release >= 0 mm (0: off), got " + std::to_string(mm));
  return set ? static_cast<double>(mm) : kDefaultLipRelease;
}

const char* seam_metric_name(SeamMetric m) { return m == SeamMetric::kEuclidean ? "euclidean" : "wrap_edges"; }

Json SkullConstraints::to_json() const {
  Json j;
  j["seam_metric"] = seam_metric;
  j["max_edge_share_step"] = max_edge_share_step;
  j["edge_length_mm"] = edge_length;
  j["seam_band_edges"] = seam_band;
  j["freed_nodes"] = freed_nodes;
  j["lip_released_nodes"] = lip_released_nodes;
  j["blended_nodes"] = blended_nodes;
  j["fixed_nodes"] = (node_class.array() == lhm::kCraniumNode).count();
  j["jaw_nodes"] = (node_class.array() == lhm::kMandibleNode).count();
  return j;
}

namespace {

double mean_edge_length(const TriMesh& m) {
  double sum = 0.0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) sum += (m.V.row(m.F(f, k)) - m.V.row(m.F(f, (k + 1) % 3))).norm();
  return m.F.rows() ? sum / (3.0 * m.F.rows()) : 0.0;
}

/// Distance from each point of P (#P by 3) to the nearest row of Q (#Q by 3); +inf when Q is empty.
Eigen::VectorXd nearest_distance(const RowMatX3d& P, const RowMatX3d& Q) {
  Eigen::VectorXd d = Eigen::VectorXd::Constant(P.rows(), std::numeric_limits<double>::infinity());
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (Q.rows()) d[i] = std::sqrt((Q.rowwise() - P.row(i)).rowwise().squaredNorm().minCoeff());
  return d;
}

RowMatX3d rows_of(const RowMatX3d& X, const std::vector<int>& idx) {
  RowMatX3d out(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = X.row(idx[k]);
  return out;
}

/// nearest_distance from the nodes `from` to the nodes `to`, not across the mouth cut: a node on
/// one lip's side (lip_side +-1, lhm/mouth_cut.hpp) does not see the nodes of the other side (the
/// cut separates their tets, so the seam blend need not bridge it). Without a cut (lip_side
/// empty) plain nearest_distance.
Eigen::VectorXd nearest_distance_same_side(const RowMatX3d& X, const Eigen::VectorXi& lip_side,
                                           const std::vector<int>& from, const std::vector<int>& to) {
  if (lip_side.size() == 0) return nearest_distance(rows_of(X, from), rows_of(X, to));
  Eigen::VectorXd d(static_cast<Eigen::Index>(from.size()));
  for (int s : {-1, 0, 1}) {
    std::vector<int> idx, p, q;
    for (std::size_t k = 0; k < from.size(); ++k)
      if (lip_side[from[k]] == s) {
        idx.push_back(static_cast<int>(k));
        p.push_back(from[k]);
      }
    if (idx.empty()) continue;
    for (int n : to)
      if (s == 0 || lip_side[n] != -s) q.push_back(n);
    const Eigen::VectorXd ds = nearest_distance(rows_of(X, p), rows_of(X, q));
    for (std::size_t k = 0; k < idx.size(); ++k) d[idx[k]] = ds[static_cast<Eigen::Index>(k)];
  }
  return d;
}

/// The lip line: the polyline mouth_corner_R -> stomion -> mouth_corner_L on the skin, the
/// stomion being the midpoint of the upper_lip and lower_lip landmarks. Empty when the model
/// lacks one of them.
std::vector<Eigen::Vector3d> lip_line(const lhm::HeadModel& model) {
  auto find = [&](const char* name) -> const lhm::Landmark* {
    for (const lhm::Landmark& l : model.landmarks)
      if (l.name == name && l.skin_vertex >= 0 && l.skin_vertex < model.skin.V.rows()) return &l;
    return nullptr;
  };
  const lhm::Landmark *right = find("mouth_corner_R"), *left = find("mouth_corner_L"), *up = find("upper_lip"),
                      *low = find("lower_lip");
  if (!right || !left || !up || !low) return {};
  auto at = [&](const lhm::Landmark* l) -> Eigen::Vector3d { return model.skin.V.row(l->skin_vertex).transpose(); };
  return {at(right), 0.5 * (at(up) + at(low)), at(left)};
}

/// Distance from p to the polyline (segments between consecutive points).
double polyline_distance(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < line.size(); ++k) {
    const Eigen::Vector3d ab = line[k + 1] - line[k];
    const double t = std::clamp((p - line[k]).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (p - (line[k] + t * ab)).norm());
  }
  return best;
}

/// The skull wrap's edge graph: for each node, the wrap nodes it shares a tet edge with (both of
/// class cranium or mandible in the model, freed ones included: the rings run along the wrap).
/// Tet edges do not cross a mouth cut, so neither do the rings.
std::vector<std::vector<int>> wrap_neighbours(const lhm::HeadModel& model) {
  const RowMatX4i& T = model.tets.mesh.T;
  const Eigen::VectorXi& cls = model.tets.node_class;
  std::vector<std::vector<int>> nb(static_cast<std::size_t>(model.tets.mesh.V.rows()));
  for (Eigen::Index e = 0; e < T.rows(); ++e)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const int i = T(e, a), j = T(e, b);
        if (cls[i] == lhm::kFreeNode || cls[j] == lhm::kFreeNode) continue;
        nb[static_cast<std::size_t>(i)].push_back(j);
        nb[static_cast<std::size_t>(j)].push_back(i);
      }
  for (auto& v : nb) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return nb;
}

/// Rings from every node to the nearest of `sources` along the graph `nb` (multi-source
/// breadth-first search); INT_MAX where none is reachable.
std::vector<int> rings_to(const std::vector<std::vector<int>>& nb, const std::vector<int>& sources) {
  std::vector<int> k(nb.size(), INT_MAX);
  std::deque<int> queue;
  for (int n : sources) {
    k[static_cast<std::size_t>(n)] = 0;
    queue.push_back(n);
  }
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    for (int m : nb[static_cast<std::size_t>(n)])
      if (k[static_cast<std::size_t>(m)] == INT_MAX) {
        k[static_cast<std::size_t>(m)] = k[static_cast<std::size_t>(n)] + 1;
        queue.push_back(m);
      }
  }
  return k;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

}  // namespace

SkullConstraints build_skull_constraints(const lhm::HeadModel& model, const SkullConstraintOptions& o,
                                         const std::string& source) {
  if (!(o.seam_band >= 0.0) || !std::isfinite(o.seam_band))
    throw InputError(source, "seam_band", "must be a finite number >= 0 (skull-wrap edge lengths)");
  if (!(o.seam_width >= 0.0) || !std::isfinite(o.seam_width))
    throw InputError(source, "seam_width", "must be a finite number >= 0 (mm; 0 = seam_band alone)");
  if (!(o.max_bone_distance >= 0.0) || !std::isfinite(o.max_bone_distance))
    throw InputError(source, "max_bone_distance", "must be a finite number >= 0 (mm; 0 = off)");
  const double lip_release = lip_release_mm(o);
  if (!(lip_release >= 0.0) || !std::isfinite(lip_release))
    throw InputError(source, "lip_release", "must be a finite number >= 0 (mm; 0 = off)");
  const RowMatX3d& X = model.tets.mesh.V;
  const Eigen::Index N = X.rows();
  SkullConstraints c;
  c.node_class = model.tets.node_class;
  c.jaw_fraction = Eigen::VectorXd::Zero(N);
  c.edge_length = mean_edge_length(model.skull_wrap);
  std::vector<int> cranium, mandible;
  for (Eigen::Index n = 0; n < N; ++n) {
    if (c.node_class[n] == lhm::kCraniumNode) cranium.push_back(static_cast<int>(n));
    if (c.node_class[n] == lhm::kMandibleNode) mandible.push_back(static_cast<int>(n));
  }
  // 2. wrap nodes not supported by bone and 3. the wrap under the lips become unknowns.
  const std::vector<Eigen::Vector3d> lips = lip_release > 0.0 ? lip_line(model) : std::vector<Eigen::Vector3d>{};
  if ((o.max_bone_distance > 0.0 && model.skull.V.rows()) || !lips.empty()) {
    std::vector<int> wrap = cranium;
    wrap.insert(wrap.end(), mandible.begin(), mandible.end());
    if (o.max_bone_distance > 0.0 && model.skull.V.rows()) {
      const Eigen::VectorXd d = nearest_distance(rows_of(X, wrap), model.skull.V);
      for (std::size_t k = 0; k < wrap.size(); ++k)
        if (d[static_cast<Eigen::Index>(k)] > o.max_bone_distance) {
          c.node_class[wrap[k]] = lhm::kFreeNode;
          ++c.freed_nodes;
        }
    }
    for (int n : wrap)
      if (!lips.empty() && c.node_class[n] != lhm::kFreeNode && polyline_distance(X.row(n).transpose(), lips) < lip_release) {
        c.node_class[n] = lhm::kFreeNode;
        ++c.lip_released_nodes;
      }
    auto still = [&](const std::vector<int>& v, int cls) {
      std::vector<int> r;
      for (int n : v)
        if (c.node_class[n] == cls) r.push_back(n);
      return r;
    };
    cranium = still(cranium, lhm::kCraniumNode);
    mandible = still(mandible, lhm::kMandibleNode);
  }
  // 1. jaw share: 1 on the mandible, 0 on the cranium, smooth across the seam. k = the distance to
  // the other bone in edges (rings along the wrap, or straight distance / h), s = +-(k - 1/2),
  // t = smoothstep((s + B) / (2 B)), B = max(seam_band, seam_width / h): at least seam_band edges and
  // at least seam_width mm, whatever the level.
  for (int n : mandible) c.jaw_fraction[n] = 1.0;
  const double B = c.edge_length > 0.0 ? std::max(o.seam_band, o.seam_width / c.edge_length) : o.seam_band;
  c.seam_band = B;
  auto share = [B](double signed_edges) { return smoothstep((signed_edges + B) / (2.0 * B)); };
  const std::vector<std::vector<int>> nb = wrap_neighbours(model);
  if (B > 0.0 && c.edge_length > 0.0 && !cranium.empty() && !mandible.empty()) {
    if (o.seam_metric == SeamMetric::kWrapEdges) {
      const std::vector<int> to_cranium = rings_to(nb, cranium), to_mandible = rings_to(nb, mandible);
      auto edges = [](int k) { return k == INT_MAX ? std::numeric_limits<double>::infinity() : static_cast<double>(k); };
      for (int n : mandible) c.jaw_fraction[n] = share(edges(to_cranium[static_cast<std::size_t>(n)]) - 0.5);
      for (int n : cranium) c.jaw_fraction[n] = share(-(edges(to_mandible[static_cast<std::size_t>(n)]) - 0.5));
    } else {
      const Eigen::VectorXi& sides = model.tets.lip_side;
      const Eigen::VectorXd d_to_cranium = nearest_distance_same_side(X, sides, mandible, cranium);
      const Eigen::VectorXd d_to_mandible = nearest_distance_same_side(X, sides, cranium, mandible);
      const double h = c.edge_length;
      for (std::size_t k = 0; k < mandible.size(); ++k)
        c.jaw_fraction[mandible[k]] = share(d_to_cranium[static_cast<Eigen::Index>(k)] / h - 0.5);
      for (std::size_t k = 0; k < cranium.size(); ++k)
        c.jaw_fraction[cranium[k]] = share(-(d_to_mandible[static_cast<Eigen::Index>(k)] / h - 0.5));
    }
  }
  // Nodes with a share of the jaw motion form the moving set; the rest of the wrap is fixed.
  for (Eigen::Index n = 0; n < N; ++n) {
    if (c.node_class[n] == lhm::kFreeNode) continue;
    c.node_class[n] = c.jaw_fraction[n] > 0.0 ? lhm::kMandibleNode : lhm::kCraniumNode;
    if (c.jaw_fraction[n] > 0.0 && c.jaw_fraction[n] < 1.0) ++c.blended_nodes;
  }
  for (Eigen::Index n = 0; n < N; ++n)
    if (c.node_class[n] != lhm::kFreeNode)
      for (int m : nb[static_cast<std::size_t>(n)])
        if (c.node_class[m] != lhm::kFreeNode)
          c.max_edge_share_step = std::max(c.max_edge_share_step, std::abs(c.jaw_fraction[n] - c.jaw_fraction[m]));
  c.seam_metric = seam_metric_name(o.seam_metric);
  return c;
}

RowMatX3d skull_displacements(const lhm::HeadModel& model, const SkullConstraints& c,
                              const std::array<double, 52>& weights, double scale) {
  const RowMatX3d& X = model.tets.mesh.V;
  RowMatX3d u = RowMatX3d::Zero(X.rows(), 3);
  if (!has_jaw_motion(weights)) return u;
  const RigidMotion full = jaw_motion(model, weights, scale);
  for (Eigen::Index n = 0; n < X.rows(); ++n) {
    const double t = c.jaw_fraction[n];
    if (c.node_class[n] != lhm::kMandibleNode || t <= 0.0) continue;
    const RigidMotion m = t >= 1.0 ? full : jaw_motion(model, weights, scale * t);
    u.row(n) = (m.apply(X.row(n).transpose()) - X.row(n).transpose()).transpose();
  }
  return u;
}

}  // namespace softdeca::fem
