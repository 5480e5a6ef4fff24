// The open mouth: the tet layers cut along the lip line (mouth_cut.hpp has the construction).
#include "lhm/mouth_cut.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "core/log.hpp"
#include "lhm/tet_grid.hpp"

namespace softdeca::lhm {

Json MouthCut::to_json() const {
  Json j;
  j["applied"] = applied;
  if (!note.empty()) j["note"] = note;
  j["upper_tets"] = upper_tets;
  j["lower_tets"] = lower_tets;
  j["cut_faces"] = cut_faces;
  j["duplicated_nodes"] = duplicated_nodes;
  j["reclassified_wrap_nodes"] = reclassified_wrap_nodes;
  j["upper_skin_vertices"] = upper_skin_vertices;
  j["lower_skin_vertices"] = lower_skin_vertices;
  j["reembedded_vertices"] = reembedded_vertices;
  j["max_reembed_distance_mm"] = max_reembed_distance;
  return j;
}

namespace {

/// The lip frame and line of step 1; valid = false without the landmarks.
struct LipFrame {
  bool valid = false;
  Eigen::Vector3d m, ex, ey, ez;
  double xi_right = 0, xi_left = 0, eta_right = 0, eta_left = 0;
  double half_height = 0, depth = 0;

  Eigen::Vector3d local(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - m;
    return {d.dot(ex), d.dot(ey), d.dot(ez)};
  }
  /// Side of p (step 2): +1 above the lip line, -1 below, 0 outside the mouth region.
  int side(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = local(p);
    if (!(q.x() > xi_right && q.x() < xi_left) || q.z() <= -depth) return 0;
    // eta_line: linear from the right corner to the stomion (xi = eta = 0) and on to the left.
    const double line = q.x() < 0 ? eta_right * q.x() / xi_right : eta_left * q.x() / xi_left;
    const double eta = q.y() - line;
    if (std::abs(eta) >= half_height) return 0;
    return eta > 0 ? 1 : -1;
  }
};

LipFrame lip_frame(const HeadModel& model) {
  auto find = [&](const char* name) -> const Landmark* {
    for (const Landmark& l : model.landmarks)
      if (l.name == name && l.skin_vertex >= 0 && l.skin_vertex < model.skin.V.rows()) return &l;
    return nullptr;
  };
  const Landmark *r = find("mouth_corner_R"), *l = find("mouth_corner_L"), *up = find("upper_lip"), *low = find("lower_lip");
  LipFrame f;
  if (!r || !l || !up || !low) return f;
  auto at = [&](const Landmark* k) -> Eigen::Vector3d { return model.skin.V.row(k->skin_vertex).transpose(); };
  const Eigen::Vector3d R = at(r), L = at(l), U = at(up), D = at(low);
  f.m = 0.5 * (U + D);
  f.ex = (L - R).normalized();
  const Eigen::Vector3d v = U - D;
  f.ey = (v - v.dot(f.ex) * f.ex).normalized();
  f.ez = f.ex.cross(f.ey);
  const Eigen::Vector3d qr = f.local(R), ql = f.local(L);
  f.xi_right = qr.x();
  f.xi_left = ql.x();
  f.eta_right = qr.y();
  f.eta_left = ql.y();
  f.half_height = (U - D).norm();
  f.depth = (L - R).norm();
  f.valid = f.xi_right < 0 && f.xi_left > 0 && f.half_height > 0 && f.ex.allFinite() && f.ey.allFinite();
  return f;
}

/// neighbour[t][k]: the tet across the face of t opposite its local node k (-1 on the boundary).
std::vector<std::array<int, 4>> face_neighbours(const RowMatX4i& T) {
  struct Face {
    std::array<int, 3> key;
    int tet, local;
  };
  std::vector<Face> faces;
  faces.reserve(static_cast<std::size_t>(4 * T.rows()));
  for (int t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> key;
      for (int i = 0, j = 0; i < 4; ++i)
        if (i != k) key[j++] = T(t, i);
      std::sort(key.begin(), key.end());
      faces.push_back({key, t, k});
    }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });
  std::vector<std::array<int, 4>> nb(static_cast<std::size_t>(T.rows()), {-1, -1, -1, -1});
  for (std::size_t i = 0; i + 1 < faces.size(); ++i)
    if (faces[i].key == faces[i + 1].key) {
      nb[faces[i].tet][faces[i].local] = faces[i + 1].tet;
      nb[faces[i + 1].tet][faces[i + 1].local] = faces[i].tet;
    }
  return nb;
}

/// Keeps only the largest face-connected piece of each side (the rest becomes 0).
void drop_islands(Eigen::VectorXi& side, const std::vector<std::array<int, 4>>& nb) {
  const int nt = static_cast<int>(side.size());
  std::vector<int> piece(static_cast<std::size_t>(nt), -1);
  std::vector<int> size;
  std::array<int, 2> best_piece = {-1, -1}, best_size = {0, 0};
  for (int t0 = 0; t0 < nt; ++t0) {
    if (side[t0] == 0 || piece[t0] >= 0) continue;
    const int id = static_cast<int>(size.size());
    size.push_back(0);
    std::vector<int> stack = {t0};
    piece[t0] = id;
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      ++size[id];
      for (int u : nb[t])
        if (u >= 0 && piece[u] < 0 && side[u] == side[t0]) {
          piece[u] = id;
          stack.push_back(u);
        }
    }
    const int s = side[t0] > 0 ? 0 : 1;
    if (size[id] > best_size[s]) {
      best_size[s] = size[id];
      best_piece[s] = id;
    }
  }
  for (int t = 0; t < nt; ++t)
    if (side[t] != 0 && piece[t] != best_piece[side[t] > 0 ? 0 : 1]) side[t] = 0;
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

/// The side of a set of tets: +1 when it holds upper-lip tets and no lower ones, -1 the other
/// way round, 0 when it holds both or neither.
int side_of(const std::vector<int>& tets_of_node, const Eigen::VectorXi& side) {
  bool up = false, low = false;
  for (int t : tets_of_node) {
    up = up || side[t] > 0;
    low = low || side[t] < 0;
  }
  return up == low ? 0 : up ? 1 : -1;
}

/// Step 3: splits every node whose incident tets fall into several components once the cut
/// faces are removed; a split skull-wrap node (original and copies) takes the bone of its
/// component's side (lower: mandible, upper: cranium). Returns the number of node copies added;
/// `reclassified` counts the wrap nodes whose class changed.
int split_nodes(TetLayers& tets, const Eigen::VectorXi& side, const std::vector<std::array<int, 4>>& nb,
                int& reclassified) {
  reclassified = 0;
  RowMatX4i& T = tets.mesh.T;
  const int N = static_cast<int>(tets.mesh.V.rows()), nt = static_cast<int>(T.rows());
  std::vector<std::vector<int>> incident(static_cast<std::size_t>(N));
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k) incident[T(t, k)].push_back(t);
  std::vector<Eigen::Vector3d> new_pos;
  std::vector<int> new_class;
  for (int n = 0; n < N; ++n) {
    const std::vector<int>& in = incident[n];
    bool up = false, low = false;
    for (int t : in) {
      up = up || side[t] > 0;
      low = low || side[t] < 0;
    }
    if (!up || !low) continue;
    std::vector<int> parent(in.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (std::size_t a = 0; a < in.size(); ++a) {
      const int t = in[a];
      for (int k = 0; k < 4; ++k) {
        const int u = nb[t][k];
        if (T(t, k) == n || u < 0) continue;  // the face opposite n does not contain n
        if (side[t] * side[u] < 0) continue;  // a cut face
        const auto it = std::find(in.begin(), in.end(), u);
        if (it == in.end()) continue;
        parent[find_root(parent, static_cast<int>(a))] = find_root(parent, static_cast<int>(it - in.begin()));
      }
    }
    // Components in the order of their first tet; the first keeps n.
    std::vector<int> copy_of_root(in.size(), -2);
    const int keep = find_root(parent, 0);
    copy_of_root[keep] = n;
    std::vector<std::vector<int>> component(in.size());  // tets per root
    for (std::size_t a = 0; a < in.size(); ++a) {
      const int root = find_root(parent, static_cast<int>(a));
      component[root].push_back(in[a]);
      if (copy_of_root[root] == -2) {
        copy_of_root[root] = N + static_cast<int>(new_pos.size());
        new_pos.push_back(tets.mesh.V.row(n).transpose());
        new_class.push_back(tets.node_class[n]);
      }
      const int node = copy_of_root[root];
      if (node == n) continue;
      for (int k = 0; k < 4; ++k)
        if (T(in[a], k) == n) T(in[a], k) = node;
    }
    // The bone of each piece of a split skull-wrap node (free nodes stay free).
    const int original_class = tets.node_class[n];
    if (original_class == kFreeNode) continue;
    for (std::size_t r = 0; r < in.size(); ++r) {
      if (component[r].empty()) continue;
      const int s = side_of(component[r], side);
      if (s == 0) continue;
      const int cls = s > 0 ? kCraniumNode : kMandibleNode;
      if (cls == original_class) continue;
      const int node = copy_of_root[r];
      if (node == n) tets.node_class[n] = cls;
      else new_class[static_cast<std::size_t>(node - N)] = cls;
      ++reclassified;
    }
  }
  const int added = static_cast<int>(new_pos.size());
  tets.mesh.V.conservativeResize(N + added, 3);
  tets.node_class.conservativeResize(N + added);
  for (int i = 0; i < added; ++i) {
    tets.mesh.V.row(N + i) = new_pos[static_cast<std::size_t>(i)].transpose();
    tets.node_class[N + i] = new_class[static_cast<std::size_t>(i)];
  }
  return added;
}

}  // namespace

MouthCut cut_mouth(HeadModel& model) {
  TetLayers& tets = model.tets;
  const int nt = tets.mesh.num_tets(), ns = model.skin.num_vertices();
  if (nt == 0) throw std::invalid_argument("cut_mouth: build the tet layers first");
  if (model.embedding.tet.size() != ns) throw std::invalid_argument("cut_mouth: embed the skin first");
  MouthCut cut;
  cut.tet_side = Eigen::VectorXi::Zero(nt);
  cut.skin_side = Eigen::VectorXi::Zero(ns);
  const LipFrame frame = lip_frame(model);
  if (!frame.valid) {
    cut.note = "no landmarks mouth_corner_L/R, upper_lip, lower_lip (or degenerate): the mesh stays closed";
    log::warn("mouth cut: %s", cut.note.c_str());
    return cut;
  }
  // Step 2: the sides of the skin vertices; a tet takes the side of most of the region's skin
  // vertices it hosts (so that few of them need re-embedding), else that of its centroid.
  std::vector<std::array<int, 2>> hosted(static_cast<std::size_t>(nt), {0, 0});  // upper, lower
  for (int v = 0; v < ns; ++v) {
    const int s = frame.side(model.skin.V.row(v).transpose());
    cut.skin_side[v] = s;
    cut.upper_skin_vertices += s > 0;
    cut.lower_skin_vertices += s < 0;
    if (s != 0) ++hosted[model.embedding.tet[v]][s > 0 ? 0 : 1];
  }
  for (int t = 0; t < nt; ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) c += tets.mesh.V.row(tets.mesh.T(t, k)).transpose();
    const int by_centroid = frame.side(c / 4.0);
    const auto [up, low] = hosted[t];
    cut.tet_side[t] = up > low ? 1 : low > up ? -1 : up > 0 && by_centroid == 0 ? 1 : by_centroid;
  }
  const std::vector<std::array<int, 4>> nb = face_neighbours(tets.mesh.T);
  drop_islands(cut.tet_side, nb);
  int cut_faces = 0;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k)
      if (nb[t][k] > t && cut.tet_side[t] * cut.tet_side[nb[t][k]] < 0) ++cut_faces;
  if (cut_faces == 0) {
    cut.note = "no tet faces between the two lips' sides (mouth region empty)";
    log::warn("mouth cut: %s", cut.note.c_str());
    return cut;
  }
  // Step 3. A cut face whose three nodes all stay shared (each joined around through
  // unclassified tets: the cut's boundary) cannot open; its tet with fewer hosted skin vertices
  // leaves the region and the split is redone from the closed mesh.
  const TetLayers closed = tets;
  for (int pass = 0;; ++pass) {
    cut.duplicated_nodes = split_nodes(tets, cut.tet_side, nb, cut.reclassified_wrap_nodes);
    const std::vector<std::array<int, 4>> joined = face_neighbours(tets.mesh.T);
    std::vector<int> unopened;
    for (int t = 0; t < nt; ++t)
      for (int k = 0; k < 4; ++k) {
        const int u = joined[t][k];
        if (u > t && cut.tet_side[t] * cut.tet_side[u] < 0)
          unopened.push_back(hosted[t][0] + hosted[t][1] < hosted[u][0] + hosted[u][1] ? t : u);
      }
    if (unopened.empty()) break;
    if (pass == 50) throw std::logic_error("cut_mouth: the cut does not open after 50 passes");
    tets = closed;
    for (int t : unopened) cut.tet_side[t] = 0;
    drop_islands(cut.tet_side, nb);
  }
  for (int t = 0; t < nt; ++t) {
    cut.upper_tets += cut.tet_side[t] > 0;
    cut.lower_tets += cut.tet_side[t] < 0;
    for (int k = 0; k < 4; ++k)
      if (nb[t][k] > t && cut.tet_side[t] * cut.tet_side[nb[t][k]] < 0) ++cut.cut_faces;
  }
  // The side of every node (after the split each node's tets lie on at most one side of the cut).
  {
    std::vector<std::vector<int>> incident(static_cast<std::size_t>(tets.mesh.num_nodes()));
    for (int t = 0; t < nt; ++t)
      if (cut.tet_side[t] != 0)
        for (int k = 0; k < 4; ++k) incident[tets.mesh.T(t, k)].push_back(t);
    tets.lip_side = Eigen::VectorXi::Zero(tets.mesh.num_nodes());
    for (int n = 0; n < tets.mesh.num_nodes(); ++n) tets.lip_side[n] = side_of(incident[n], cut.tet_side);
  }
  // Step 4: every skin vertex of a side in a tet of that side.
  Embedding& e = model.embedding;
  if (e.dist.size() != ns) e.dist = Eigen::VectorXd::Zero(ns);
  std::array<std::vector<int>, 2> side_tets;  // [0] upper, [1] lower
  for (int t = 0; t < nt; ++t)
    if (cut.tet_side[t] != 0) side_tets[cut.tet_side[t] > 0 ? 0 : 1].push_back(t);
  for (int v = 0; v < ns; ++v) {
    const Eigen::Vector3d p = model.skin.V.row(v).transpose();
    const int s = cut.skin_side[v];
    if (s == 0 || cut.tet_side[e.tet[v]] == s) continue;
    int best = -1;
    double best_min = -std::numeric_limits<double>::infinity();
    Bary best_b;
    for (int t : side_tets[s > 0 ? 0 : 1]) {
      const Bary b = barycentric(tets.mesh, t, p);
      if (b.minCoeff() > best_min) {
        best_min = b.minCoeff();
        best = t;
        best_b = b;
      }
    }
    Bary b = best_b.cwiseMax(0.0);
    b /= b.sum();
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) q += b[k] * tets.mesh.V.row(tets.mesh.T(best, k)).transpose();
    const double d = (q - p).norm();
    e.tet[v] = best;
    e.bary.row(v) = b;
    e.dist[v] = std::max(e.dist[v], d);
    ++cut.reembedded_vertices;
    cut.max_reembed_distance = std::max(cut.max_reembed_distance, d);
  }
  e.max_outside_distance = ns ? e.dist.maxCoeff() : 0.0;
  cut.applied = true;
  log::info("mouth cut: %d upper / %d lower tets, %d cut faces, %d node copies (%d wrap nodes to their side's bone); "
            "%d skin vertices re-embedded on their side (up to %.2f mm)",
            cut.upper_tets, cut.lower_tets, cut.cut_faces, cut.duplicated_nodes, cut.reclassified_wrap_nodes,
            cut.reembedded_vertices, cut.max_reembed_distance);
  return cut;
}

Json apply_model_options(HeadModel& model, const ModelOptions& options) {
  Json applied = Json::object();
  if (options.mouth_cut) {
    if (model.tets.lip_side.size() != 0) throw std::invalid_argument("apply_model_options: the model is already cut");
    applied["mouth_cut"] = cut_mouth(model).to_json();
  }
  return applied;
}

}  // namespace softdeca::lhm
