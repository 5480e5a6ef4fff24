// The tet stages on the real procedural template (small level): conforming split, exact volume,
// embedding, muscle labels, and every check_model invariant.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>

#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_grid.hpp"
#include "lhm/tet_layers.hpp"

using namespace softdeca;

namespace {

// Level 4 (the default): at level 3 the coarse skull wrap stands off the bone by more than the
// tissue depth in places and 60 % of the skin lies inside it.
constexpr int kLevel = 4;

/// Template anatomy and wraps, built once for all tests of this program.
const lhm::HeadModel& base_model() {
  static const lhm::HeadModel m = [] {
    lhm::HeadModel h;
    lhm::TemplateOptions opt;
    opt.level = kLevel;
    h.level = kLevel;
    lhm::build_template_geometry(h, opt);
    lhm::build_wraps(h, kLevel);
    return h;
  }();
  return m;
}

lhm::HeadModel with_tets(int layers) {
  lhm::HeadModel m = base_model();
  lhm::build_tet_layers(m, layers);
  lhm::embed_skin(m);
  return m;
}

Eigen::Vector3d centroid(const TetMesh& mesh, int t) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) c += mesh.V.row(mesh.T(t, i)).transpose();
  return c / 4.0;
}

}  // namespace

TEST(Template, ConformingSplitExactVolumeAllLayers) {
  for (int layers : {1, 2, 3}) {
    const lhm::HeadModel m = with_tets(layers);
    const TetMesh& T = m.tets.mesh;
    const int nw = m.skull_wrap.num_vertices(), nf = m.skull_wrap.num_faces();
    // Triangle use counts: 2 for interior, 1 for the skull_wrap (shell 0) and skin_wrap
    // (shell 2K) faces, nothing else.
    std::map<std::array<int, 3>, int> use;
    for (int t = 0; t < T.num_tets(); ++t)
      for (int k = 0; k < 4; ++k) {
        std::array<int, 3> f;
        for (int i = 0, j = 0; i < 4; ++i)
          if (i != k) f[j++] = T.T(t, i);
        std::sort(f.begin(), f.end());
        ++use[f];
      }
    int boundary = 0, bad = 0;
    for (const auto& [tri, n] : use) {
      const bool inner = tri[2] < nw, outer = tri[0] >= 2 * layers * nw;
      if (inner || outer) ++boundary;
      if (n != (inner || outer ? 1 : 2)) ++bad;
    }
    EXPECT_EQ(bad, 0) << "layers " << layers;
    EXPECT_EQ(boundary, 2 * nf) << "layers " << layers;
    const Eigen::VectorXd vol = lhm::tet_volumes(T);
    EXPECT_GT(vol.minCoeff(), 0.0);
    const double between = enclosed_volume(m.skin_wrap) - enclosed_volume(m.skull_wrap);
    EXPECT_NEAR(vol.sum() / between, 1.0, 1e-9) << "layers " << layers;
  }
}

TEST(Template, EmbeddingReproducesSkin) {
  const lhm::HeadModel m = with_tets(2);
  const auto& e = m.embedding;
  const TetMesh& T = m.tets.mesh;
  int inside = 0;
  for (int v = 0; v < m.skin.num_vertices(); ++v) {
    ASSERT_GE(e.tet[v], 0);
    Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
    for (int i = 0; i < 4; ++i) x += e.bary(v, i) * T.V.row(T.T(e.tet[v], i));
    if (e.dist[v] > 0) {
      ASSERT_NEAR((x - m.skin.V.row(v)).norm(), e.dist[v], 1e-6);
      continue;
    }
    ++inside;
    ASSERT_LT((x - m.skin.V.row(v)).norm(), 1e-9) << "vertex " << v;
  }
  EXPECT_EQ(inside + e.num_outside, m.skin.num_vertices());
  // The rest lies in the mouth cavity and the eye sockets, inside the skull wrap (level 4:
  // 4770 of 24875, 97 % of them more than 8 mm below the skin wrap).
  EXPECT_GT(inside, m.skin.num_vertices() / 2);
}

TEST(Template, MuscleTetsLieInsideTheirMuscle) {
  const lhm::HeadModel m = with_tets(2);
  const TetMesh& T = m.tets.mesh;
  std::vector<lhm::SurfaceQuery> q;
  std::vector<TriMesh> surfaces;
  for (const auto& mu : m.muscle_table) {
    TriMesh s;
    s.V = m.muscles.V;
    s.F = m.muscles.F.middleRows(mu.first_face, mu.num_faces);
    surfaces.push_back(s);
    q.emplace_back(s);
  }
  // Does tet t contain a vertex of muscle mu (the fallback rule for muscles thinner than tets)?
  auto holds_vertex = [&](int t, int mu) {
    Eigen::Matrix3d M;
    const Eigen::Vector3d x0 = T.V.row(T.T(t, 0));
    for (int i = 0; i < 3; ++i) M.col(i) = T.V.row(T.T(t, i + 1)).transpose() - x0;
    const Eigen::Matrix3d Minv = M.inverse();
    const auto& F = surfaces[mu].F;
    for (int f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d l = Minv * (surfaces[mu].V.row(F(f, k)).transpose() - x0);
        if (l.minCoeff() >= -1e-9 && l.sum() <= 1 + 1e-9) return true;
      }
    return false;
  };
  std::vector<int> per_muscle(m.muscle_table.size(), 0);
  for (int t = 0; t < T.num_tets(); ++t) {
    const int mu = m.tets.muscle[t];
    if (mu < 0) continue;
    ASSERT_LT(mu, static_cast<int>(q.size()));
    ++per_muscle[mu];
    ASSERT_EQ(m.tets.region[t], lhm::kMuscleLayer);
    ASSERT_TRUE(q[mu].inside(centroid(T, t)) || holds_vertex(t, mu))
        << "tet " << t << " muscle " << m.muscle_table[mu].name;
    ASSERT_NEAR(m.tets.fibre.row(t).norm(), 1.0, 1e-12);
  }
  // A muscle without tets must have no part in a muscle-layer tet that no other muscle holds:
  // it lies outside the muscle layer (inside the skull wrap) or shares its tets with an
  // overlapping muscle (the buccinator under the orbicularis oris and the zygomatici at level 4).
  const lhm::TetGrid grid(T);
  int without = 0;
  for (std::size_t i = 0; i < per_muscle.size(); ++i) {
    if (per_muscle[i] > 0) continue;
    ++without;
    for (int v = 0; v < surfaces[i].F.rows(); ++v) {
      const Eigen::Vector3d p = surfaces[i].V.row(surfaces[i].F(v, 0));
      const auto hit = grid.locate(p, 1e-9);
      if (!hit || m.tets.region[hit->first] != lhm::kMuscleLayer) continue;
      ASSERT_GE(m.tets.muscle[hit->first], 0) << m.muscle_table[i].name << " has no tets but lies in a free one";
    }
  }
  EXPECT_LT(without, static_cast<int>(per_muscle.size()) / 2);
}

TEST(Template, CheckModelOk) {
  const lhm::HeadModel m = with_tets(2);
  const Json j = lhm::check_model(m);
  EXPECT_TRUE(j["ok"].get<bool>()) << j["problems"].dump(2);
  EXPECT_EQ(j["wrap_self_intersections"]["skin_wrap"].get<int>(), 0);
  EXPECT_GT(j["min_layer_thickness_mm"]["skull_wrap_to_muscle_wrap"].get<double>(), 0.0);
  EXPECT_GT(j["min_layer_thickness_mm"]["muscle_wrap_to_skin_wrap"].get<double>(), 0.0);
  EXPECT_TRUE(j["tet_conformity"]["conforming"].get<bool>());
  EXPECT_GT(j["tissue_depth_mm"]["face"]["vertices"].get<int>(), 0);
}

// The skull measurements of check_model (the code path of template, fit and import): the skull
// height is the cranium's top minus the mandible's bottom along +Y, the gonia are symmetric
// mandible points at the angle (low, behind the teeth, lateral), and a figure outside its adult
// range is a warning naming it.
TEST(Template, SkullMeasurements) {
  const lhm::HeadModel m = with_tets(1);
  const Json j = lhm::check_model(m);
  const Json& s = j["skull_measurements"];
  double top = -1e300, bottom = 1e300;
  for (int v = 0; v < m.skull.num_vertices(); ++v) {
    if (m.skull_part[v] == lhm::kCranium) top = std::max(top, m.skull.V(v, 1));
    if (m.skull_part[v] == lhm::kMandible) bottom = std::min(bottom, m.skull.V(v, 1));
  }
  EXPECT_NEAR(s["vertex_menton"]["mm"].get<double>(), top - bottom, 1e-9);
  const Json& gl = s["bigonial_breadth"]["gonion_L"];
  const Json& gr = s["bigonial_breadth"]["gonion_R"];
  const Eigen::Vector3d L(gl[0].get<double>(), gl[1].get<double>(), gl[2].get<double>());
  const Eigen::Vector3d R(gr[0].get<double>(), gr[1].get<double>(), gr[2].get<double>());
  EXPECT_NEAR(s["bigonial_breadth"]["mm"].get<double>(), (L - R).norm(), 1e-9);
  EXPECT_NEAR(L.x(), -R.x(), 2.0);  // the template is symmetric up to its meshing
  EXPECT_NEAR(L.y(), R.y(), 3.0);
  EXPECT_GT(L.x(), 30.0);
  EXPECT_LT(L.y(), -70.0);  // at the angle: below the occlusal plane,
  EXPECT_LT(L.z(), 10.0);   // behind the teeth
  for (const char* name : {"bigonial_breadth", "vertex_menton"}) {
    const bool in = s[name]["in_range"].get<bool>();
    bool warned = false;
    for (const Json& w : j["warnings"]) warned = warned || w.get<std::string>().rfind(name, 0) == 0;
    EXPECT_EQ(warned, !in) << name;
  }
}

// The anatomy figures of check_model (the code path of template, fit and import) in their adult
// ranges: bigonial breadth 90-100 mm, skull vertex-menton 190-210 mm (spine excluded), every
// landmark with a published range inside it (template version 3).
TEST(Template, AnatomyFiguresInAdultRanges) {
  const lhm::HeadModel m = with_tets(1);
  const Json j = lhm::check_model(m);
  const Json& s = j["skull_measurements"];
  EXPECT_TRUE(s["bigonial_breadth"]["in_range"].get<bool>()) << s["bigonial_breadth"].dump();
  EXPECT_TRUE(s["vertex_menton"]["in_range"].get<bool>()) << s["vertex_menton"].dump();
  const Json& td = j["tissue_depth_mm"];
  EXPECT_EQ(td["landmarks_with_range"].get<int>(), 26);
  EXPECT_EQ(td["landmarks_in_range"].get<int>(), td["landmarks_with_range"].get<int>()) << td["landmarks"].dump(1);
  for (const Json& l : td["landmarks"])
    if (l.contains("in_range")) EXPECT_TRUE(l["in_range"].get<bool>()) << l.dump();
  // The spine is fixed bone: skull-wrap vertices whose nearest bone is spine are cranium (fixed),
  // as build_wraps assigns them (the part of the nearest skull face's first vertex).
  EXPECT_GT(j["counts"]["skull"]["parts"]["spine"]["vertices"].get<int>(), 0);
  const lhm::SurfaceQuery skull(m.skull);
  int over_spine = 0;
  for (int i = 0; i < m.skull_wrap.num_vertices(); ++i) {
    int face = -1;
    skull.distance(m.skull_wrap.V.row(i).transpose(), nullptr, &face);
    if (m.skull_part[m.skull.F(face, 0)] != lhm::kSpine) continue;
    ++over_spine;
    EXPECT_EQ(m.skull_wrap_part[i], lhm::kCranium) << "wrap vertex " << i;
  }
  EXPECT_GT(over_spine, 0);
}
