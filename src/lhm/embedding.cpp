// Barycentric embedding of the detailed skin in the tet layers (DESIGN §3 "Embedding").
// Point location through a uniform grid of tet bounding boxes (each cell lists the tets whose
// box overlaps it, CSR layout); vertices inside no tet are projected onto the tet mesh's
// boundary (skull_wrap or skin_wrap, CGAL AABB queries via SurfaceQuery).
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "core/log.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_grid.hpp"

namespace softdeca::lhm {

void embed_skin(HeadModel& model) {
  const TetMesh& mesh = model.tets.mesh;
  if (mesh.num_tets() == 0) throw std::invalid_argument("embed_skin: build the tet layers first");
  const TriMesh& skin = model.skin;
  const int ns = skin.num_vertices();
  Embedding& e = model.embedding;
  e = Embedding{};
  e.tet = Eigen::VectorXi::Constant(ns, -1);
  e.bary.setZero(ns, 4);
  e.dist = Eigen::VectorXd::Zero(ns);

  const TetGrid grid(mesh);
  constexpr double kInsideTol = 1e-12;  // barycentric slack for vertices on tet faces
  std::vector<int> outside;
  for (int v = 0; v < ns; ++v) {
    if (auto hit = grid.locate(skin.V.row(v).transpose(), kInsideTol)) {
      e.tet[v] = hit->first;
      e.bary.row(v) = hit->second;
    } else {
      outside.push_back(v);
    }
  }

  // Outside every tet: the nearest point of the tet mesh lies on its boundary, skull_wrap or
  // skin_wrap. Embed that point (barycentrics clamped to >= 0 and renormalised, so the vertex
  // is interpolated at its projection) and record the distance.
  if (!outside.empty()) {
    const SurfaceQuery inner(model.skull_wrap), outer(model.skin_wrap);
    for (int v : outside) {
      const Eigen::Vector3d p = skin.V.row(v).transpose();
      Eigen::Vector3d qi, qo;
      const double di = inner.distance(p, &qi), dout = outer.distance(p, &qo);
      const Eigen::Vector3d q = di <= dout ? qi : qo;
      auto hit = grid.locate(q, 1e-6);
      if (!hit) throw std::runtime_error("embed_skin: projection of skin vertex " + std::to_string(v) +
                                         " onto the wraps lies in no tet");
      Bary b = hit->second.cwiseMax(0.0);
      b /= b.sum();
      e.tet[v] = hit->first;
      e.bary.row(v) = b;
      e.dist[v] = std::min(di, dout);
    }
  }
  e.num_outside = static_cast<int>(outside.size());
  e.max_outside_distance = ns ? e.dist.maxCoeff() : 0.0;
  log::info("embedding: %d skin vertices, %d outside every tet (max distance %.3f mm)", ns,
            e.num_outside, e.max_outside_distance);
}

}  // namespace softdeca::lhm
