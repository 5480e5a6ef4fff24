// Tet layers, embedding and model checks on a synthetic head (concentric perturbed icospheres).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <array>
#include <map>
#include <numeric>

#include "core/error.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_layers.hpp"
#include "synthetic_head.hpp"

using namespace softdeca;

namespace {

/// How many tets share each triangle (sorted node triple).
std::map<std::array<int, 3>, int> triangle_use(const TetMesh& mesh) {
  std::map<std::array<int, 3>, int> use;
  for (int t = 0; t < mesh.num_tets(); ++t)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> f;
      for (int i = 0, j = 0; i < 4; ++i)
        if (i != k) f[j++] = mesh.T(t, i);
      std::sort(f.begin(), f.end());
      ++use[f];
    }
  return use;
}

std::array<int, 3> sorted_face(const RowMatX3i& F, int f, int offset) {
  std::array<int, 3> a = {F(f, 0) + offset, F(f, 1) + offset, F(f, 2) + offset};
  std::sort(a.begin(), a.end());
  return a;
}

/// Every interior triangle in exactly two tets, every wrap-boundary triangle (shell 0 and
/// shell 2K faces) in exactly one, nothing else in one.
void expect_conforming(const lhm::HeadModel& m) {
  const int nw = m.skull_wrap.num_vertices(), nf = m.skull_wrap.num_faces();
  const int K = m.tets.layers_per_tissue;
  auto use = triangle_use(m.tets.mesh);
  std::map<std::array<int, 3>, int> boundary;
  for (int f = 0; f < nf; ++f) {
    boundary[sorted_face(m.skull_wrap.F, f, 0)] = 1;
    boundary[sorted_face(m.skull_wrap.F, f, 2 * K * nw)] = 1;
  }
  int bad = 0, found_boundary = 0;
  for (const auto& [tri, n] : use) {
    const bool is_boundary = boundary.count(tri) > 0;
    found_boundary += is_boundary;
    if (n != (is_boundary ? 1 : 2)) ++bad;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(found_boundary, 2 * nf);
}

Eigen::Vector3d centroid(const TetMesh& mesh, int t) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) c += mesh.V.row(mesh.T(t, i)).transpose();
  return c / 4.0;
}

}  // namespace

TEST(SplitPrism, AllIndexOrdersGivePositiveConformingTets) {
  // A skewed prism; every assignment of 6 distinct global indices must give 3 positive tets
  // whose volumes sum to the prism's, and cut each quad by the diagonal at its smallest index.
  const Eigen::Vector3d x[6] = {{0, 0, 0}, {2, 0, 0}, {0.3, 1.7, 0}, {0.2, 0.1, 1.2}, {2.4, 0.3, 1.0}, {0.5, 2.0, 1.3}};
  std::array<int, 6> ids = {0, 1, 2, 3, 4, 5};
  // Volume of the prism whose side quads are cut as the rule says (divergence theorem on the
  // closed surface: 2 triangles + 3 quads (i, j, j+3, i+3), each cut at its smallest index).
  auto prism_volume = [&](const std::array<int, 6>& p) {
    TriMesh s;
    s.V.resize(6, 3);
    for (int i = 0; i < 6; ++i) s.V.row(i) = x[i].transpose();
    s.F.resize(8, 3);
    s.F.row(0) << 0, 2, 1;
    s.F.row(1) << 3, 4, 5;
    int f = 2;
    for (auto [i, j] : {std::pair{0, 1}, {1, 2}, {2, 0}}) {
      const int q[4] = {i, j, j + 3, i + 3};  // outward cyclic order
      const int k = static_cast<int>(std::min_element(q, q + 4, [&](int a, int b) { return p[a] < p[b]; }) - q);
      const int a = q[k], b = q[(k + 1) % 4], c = q[(k + 2) % 4], d = q[(k + 3) % 4];
      s.F.row(f++) << a, b, c;
      s.F.row(f++) << a, c, d;
    }
    return enclosed_volume(s);
  };
  int perms = 0;
  do {
    // Global index of prism vertex i is ids[i]; positions stay attached to the prism vertex.
    std::array<int, 6> p;
    std::map<int, int> local;
    for (int i = 0; i < 6; ++i) p[i] = 10 + ids[i], local[p[i]] = i;
    const auto tets = lhm::split_prism(p);
    double sum = 0;
    std::map<std::array<int, 3>, int> faces;
    for (const auto& t : tets) {
      const double v = tet_signed_volume(x[local[t[0]]], x[local[t[1]]], x[local[t[2]]], x[local[t[3]]]);
      EXPECT_GT(v, 0.0);
      sum += v;
    }
    EXPECT_NEAR(sum, prism_volume(p), 1e-12);
    // Each quad (i, j, j+3, i+3): the tets must contain the diagonal from its smallest index.
    for (auto [i, j] : {std::pair{0, 1}, {1, 2}, {2, 0}}) {
      const int q[4] = {p[i], p[j], p[j + 3], p[i + 3]};
      const int k = static_cast<int>(std::min_element(q, q + 4) - q);
      const int a = q[k], b = q[(k + 2) % 4];
      bool has = false;
      for (const auto& t : tets)
        has = has || (std::count(t.begin(), t.end(), a) && std::count(t.begin(), t.end(), b));
      EXPECT_TRUE(has) << "quad diagonal " << a << "-" << b;
    }
    ++perms;
  } while (std::next_permutation(ids.begin(), ids.end()));
  EXPECT_EQ(perms, 720);
}

TEST(TetLayers, ConformingPositiveAndVolumeExact) {
  for (int layers : {1, 2, 3}) {
    lhm::HeadModel m = test::synthetic_head(3);
    lhm::build_tet_layers(m, layers);
    const TetMesh& T = m.tets.mesh;
    const int nw = m.skull_wrap.num_vertices(), nf = m.skull_wrap.num_faces();
    ASSERT_EQ(T.num_nodes(), (2 * layers + 1) * nw);
    ASSERT_EQ(T.num_tets(), 3 * nf * 2 * layers);
    const Eigen::VectorXd vol = lhm::tet_volumes(T);
    EXPECT_GT(vol.minCoeff(), 0.0);
    const double between = enclosed_volume(m.skin_wrap) - enclosed_volume(m.skull_wrap);
    EXPECT_NEAR(vol.sum() / between, 1.0, 1e-9) << "layers " << layers;
    expect_conforming(m);
    // Layers and regions: K muscle layers next to the skull wrap, then K fat layers.
    for (int t = 0; t < T.num_tets(); ++t) {
      ASSERT_EQ(m.tets.layer[t], t / (3 * nf));
      ASSERT_EQ(m.tets.region[t], m.tets.layer[t] < layers ? lhm::kMuscleLayer : lhm::kFat);
    }
    // Node classes: skull-wrap nodes follow their bone part, all others are free.
    for (int v = 0; v < T.num_nodes(); ++v) {
      const int expected = v >= nw ? lhm::kFreeNode
                                   : (m.skull_wrap_part[v] == lhm::kMandible ? lhm::kMandibleNode : lhm::kCraniumNode);
      ASSERT_EQ(m.tets.node_class[v], expected);
    }
    EXPECT_GT((m.tets.node_class.array() == lhm::kMandibleNode).count(), 0);
  }
}

TEST(TetLayers, MuscleLabelsAndFibres) {
  lhm::HeadModel m = test::synthetic_head(4);
  lhm::build_tet_layers(m, 2);
  const TetMesh& T = m.tets.mesh;
  std::vector<int> per_muscle(m.muscle_table.size(), 0);
  std::vector<lhm::SurfaceQuery> q;
  for (const auto& mu : m.muscle_table) {
    TriMesh s;
    s.V = m.muscles.V;
    s.F = m.muscles.F.middleRows(mu.first_face, mu.num_faces);
    q.emplace_back(s);
  }
  for (int t = 0; t < T.num_tets(); ++t) {
    const int mu = m.tets.muscle[t];
    const Eigen::Vector3d c = centroid(T, t);
    if (mu < 0) {
      ASSERT_DOUBLE_EQ(m.tets.fibre.row(t).norm(), 0.0);
      if (m.tets.region[t] == lhm::kMuscleLayer)
        for (const auto& s : q) ASSERT_FALSE(s.inside(c)) << "unlabelled tet " << t << " inside a muscle";
      continue;
    }
    ++per_muscle[mu];
    ASSERT_EQ(m.tets.region[t], lhm::kMuscleLayer);
    ASSERT_TRUE(q[mu].inside(c)) << "tet " << t;
    const Eigen::Vector3d f = m.tets.fibre.row(t);
    ASSERT_NEAR(f.norm(), 1.0, 1e-12);
    const auto& info = m.muscle_table[mu];
    if (info.group == "orbicularis_oris") {
      // Ring tangent: perpendicular to the ring's axis and to the radial direction, up to the
      // discretisation of the tangent to the 48 cross-sections (half a step: sin 3.75 deg).
      const Eigen::Vector3d n = Eigen::Vector3d(0, -0.3, 1).normalized();
      const Eigen::Vector3d centre = 0.5 * (info.origin + info.insertion);
      Eigen::Vector3d radial = c - centre;
      radial -= radial.dot(n) * n;
      EXPECT_LT(std::abs(f.dot(n)), 0.05);
      EXPECT_LT(std::abs(f.dot(radial.normalized())), 0.1);
    } else {
      EXPECT_NEAR(f.dot((info.insertion - info.origin).normalized()), 1.0, 1e-12);
    }
  }
  for (std::size_t i = 0; i < per_muscle.size(); ++i) EXPECT_GT(per_muscle[i], 0) << m.muscle_table[i].name;
}

TEST(TetLayers, InvertedWrapsThrowWithTetIndex) {
  lhm::HeadModel m = test::synthetic_head(2);
  std::swap(m.skull_wrap.V, m.skin_wrap.V);  // skin wrap now innermost: every prism inverted
  try {
    lhm::build_tet_layers(m, 1);
    FAIL() << "expected a throw";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("tet 0 "), std::string::npos) << e.what();
  }
}

TEST(Embedding, ReproducesSkinInsideAndProjectsOutside) {
  lhm::HeadModel m = test::synthetic_head(3, /*dent=*/true);
  lhm::build_tet_layers(m, 2);
  lhm::embed_skin(m);
  const auto& e = m.embedding;
  const TetMesh& T = m.tets.mesh;
  ASSERT_EQ(e.tet.size(), m.skin.num_vertices());
  EXPECT_GT(e.num_outside, 0);
  const lhm::SurfaceQuery skull_wrap(m.skull_wrap);
  int outside = 0;
  for (int v = 0; v < m.skin.num_vertices(); ++v) {
    ASSERT_GE(e.tet[v], 0);
    ASSERT_NEAR(e.bary.row(v).sum(), 1.0, 1e-12);
    Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
    for (int i = 0; i < 4; ++i) x += e.bary(v, i) * T.V.row(T.T(e.tet[v], i));
    if (e.dist[v] == 0.0) {
      ASSERT_GE(e.bary.row(v).minCoeff(), -1e-12);
      ASSERT_LT((x - m.skin.V.row(v)).norm(), 1e-9) << "vertex " << v;
    } else {
      ++outside;
      // Dented vertices sit inside the skull wrap: embedded at their projection onto it.
      const Eigen::Vector3d p = m.skin.V.row(v);
      ASSERT_TRUE(skull_wrap.inside(p));
      ASSERT_NEAR(e.dist[v], skull_wrap.distance(p), 1e-9);
      ASSERT_NEAR((x.transpose() - p).norm(), e.dist[v], 1e-6);
      ASSERT_GE(e.bary.row(v).minCoeff(), 0.0);
    }
  }
  EXPECT_EQ(outside, e.num_outside);
  EXPECT_NEAR(e.max_outside_distance, e.dist.maxCoeff(), 0);
}

TEST(CheckModel, SyntheticHeadOkAndBrokenHeadNot) {
  lhm::HeadModel m = test::synthetic_head(3);
  lhm::build_tet_layers(m, 2);
  lhm::embed_skin(m);
  Json j = lhm::check_model(m);
  EXPECT_TRUE(j["ok"].get<bool>()) << j["problems"].dump(2);
  EXPECT_TRUE(j["tet_conformity"]["conforming"].get<bool>());
  EXPECT_EQ(j["counts"]["tets"]["tets"].get<int>(), m.tets.mesh.num_tets());
  EXPECT_GT(j["tet_volume_mm3"]["min"].get<double>(), 0.0);
  EXPECT_LT(j["tet_volume_mm3"]["relative_difference"].get<double>(), 1e-9);
  EXPECT_GT(j["tet_quality"]["min"].get<double>(), 0.0);
  EXPECT_LE(j["tet_quality"]["min"].get<double>(), 1.0);
  EXPECT_EQ(j["embedding"]["outside_any_tet"].get<int>(), 0);
  EXPECT_GT(j["min_layer_thickness_mm"]["skull_wrap_to_muscle_wrap"].get<double>(), 5.0);

  // Break nesting: pull one skin-wrap vertex inside the muscle wrap.
  lhm::HeadModel broken = m;
  broken.skin_wrap.V.row(7) *= 0.5;
  Json b = lhm::check_model(broken);
  EXPECT_FALSE(b["ok"].get<bool>());
  EXPECT_FALSE(b["problems"].empty());

  // Break the embedding: a barycentric row that no longer reproduces its vertex.
  lhm::HeadModel moved = m;
  moved.embedding.bary.row(3) << 1, 0, 0, 0;
  EXPECT_FALSE(lhm::check_model(moved)["ok"].get<bool>());
}

TEST(TetLayers, SaveLoadRoundTrip) {
  lhm::HeadModel m = test::synthetic_head(2, /*dent=*/true);
  lhm::build_tet_layers(m, 2);
  lhm::embed_skin(m);
  const auto dir = std::filesystem::temp_directory_path() / "softdeca_test_tet_roundtrip";
  std::filesystem::remove_all(dir);
  lhm::save_model(m, dir);
  const lhm::HeadModel r = lhm::load_model(dir);
  EXPECT_EQ(r.tets.mesh.T, m.tets.mesh.T);
  EXPECT_EQ(r.tets.mesh.V, m.tets.mesh.V);
  EXPECT_EQ(r.tets.region, m.tets.region);
  EXPECT_EQ(r.tets.muscle, m.tets.muscle);
  EXPECT_EQ(r.tets.node_class, m.tets.node_class);
  EXPECT_EQ(r.embedding.tet, m.embedding.tet);
  EXPECT_EQ(r.embedding.bary, m.embedding.bary);
  EXPECT_EQ(r.embedding.num_outside, m.embedding.num_outside);
  std::filesystem::remove_all(dir);
}
