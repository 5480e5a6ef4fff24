// The open mouth (lhm/mouth_cut.hpp, scene key [head] mouth_cut), on the template at level 3 with
// one layer per tissue: after the cut no face joins an upper-lip tet to a lower-lip tet, the
// skin vertices of the two lips embed in disjoint tet sets, the geometry of every tet is kept
// (positive volumes), the copies of the split nodes come apart when the jaw opens, and jawOpen
// and mouthSmileLeft solves on the cut mesh converge valid. A model without the lip landmarks
// is left closed. Split skull-wrap nodes follow the bone of their side; the cut is a model
// option applied on load (lhm::apply_model_options, fem::cached_template).
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <set>

#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/skull_constraints.hpp"
#include "fem/template_cache.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/template_key.hpp"
#include "lhm/tet_layers.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

const lhm::HeadModel& small_template() { return fixtures::template_model(3, 1); }

struct CutHead {
  lhm::HeadModel model;
  lhm::MouthCut cut;
};

const CutHead& cut_template() {
  static const CutHead c = [] {
    CutHead h{small_template(), {}};
    h.cut = lhm::cut_mouth(h.model);
    return h;
  }();
  return c;
}

}  // namespace

TEST(MouthCut, NoFaceJoinsTheLipsAndTheGeometryIsKept) {
  const lhm::HeadModel& closed = small_template();
  const CutHead& h = cut_template();
  const lhm::MouthCut& cut = h.cut;
  ASSERT_TRUE(cut.applied) << cut.note;
  EXPECT_GT(cut.upper_tets, 0);
  EXPECT_GT(cut.lower_tets, 0);
  EXPECT_GT(cut.cut_faces, 0);
  EXPECT_GT(cut.duplicated_nodes, 0);
  const TetMesh& m = h.model.tets.mesh;
  ASSERT_EQ(m.num_tets(), closed.tets.mesh.num_tets());
  EXPECT_EQ(m.num_nodes(), closed.tets.mesh.num_nodes() + cut.duplicated_nodes);
  EXPECT_EQ(h.model.tets.node_class.size(), m.num_nodes());
  // Same tets in space: each corner at the same position as before, so the same volumes (> 0).
  for (int t = 0; t < m.num_tets(); ++t)
    for (int k = 0; k < 4; ++k)
      ASSERT_EQ(m.V.row(m.T(t, k)), closed.tets.mesh.V.row(closed.tets.mesh.T(t, k))) << "tet " << t;
  const Eigen::VectorXd vol = lhm::tet_volumes(h.model.tets.mesh);
  EXPECT_GT(vol.minCoeff(), 0.0);
  // Every node is used by a tet.
  std::vector<char> used(static_cast<std::size_t>(m.num_nodes()), 0);
  for (int t = 0; t < m.num_tets(); ++t)
    for (int k = 0; k < 4; ++k) used[static_cast<std::size_t>(m.T(t, k))] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
  // No face of the cut mesh is shared by an upper and a lower tet; before the cut some were.
  auto opposite_faces = [&](const RowMatX4i& T) {
    std::map<std::array<int, 3>, std::vector<int>> faces;
    for (int t = 0; t < T.rows(); ++t)
      for (int k = 0; k < 4; ++k) {
        std::array<int, 3> f;
        for (int i = 0, j = 0; i < 4; ++i)
          if (i != k) f[j++] = T(t, i);
        std::sort(f.begin(), f.end());
        faces[f].push_back(t);
      }
    int n = 0;
    for (const auto& [f, ts] : faces) {
      EXPECT_LE(ts.size(), 2u);
      if (ts.size() == 2 && cut.tet_side[ts[0]] * cut.tet_side[ts[1]] < 0) ++n;
    }
    return n;
  };
  EXPECT_EQ(opposite_faces(closed.tets.mesh.T), cut.cut_faces);
  EXPECT_EQ(opposite_faces(m.T), 0);
}

TEST(MouthCut, TheLipsSkinEmbedsInDisjointTets) {
  const CutHead& h = cut_template();
  const lhm::MouthCut& cut = h.cut;
  ASSERT_TRUE(cut.applied);
  EXPECT_GT(cut.upper_skin_vertices, 10);
  EXPECT_GT(cut.lower_skin_vertices, 10);
  std::set<int> upper, lower;
  for (int v = 0; v < h.model.skin.num_vertices(); ++v) {
    const int t = h.model.embedding.tet[v];
    if (cut.skin_side[v] > 0) upper.insert(t);
    if (cut.skin_side[v] < 0) lower.insert(t);
    if (cut.skin_side[v] != 0) EXPECT_NE(cut.tet_side[t], -cut.skin_side[v]) << "skin vertex " << v;
    EXPECT_NEAR(h.model.embedding.bary.row(v).sum(), 1.0, 1e-12);
    EXPECT_GE(h.model.embedding.bary.row(v).minCoeff(), -1e-9);
  }
  for (int t : upper) EXPECT_EQ(lower.count(t), 0u) << "tet " << t << " hosts skin of both lips";
}

// The drum under the slit: a split skull-wrap node's copy on the lower lip's side follows the
// mandible, on the upper side the cranium (before the fix both kept the closed model's class,
// the nearest bone); the seam blend does not measure across the cut, so the lower copy takes a
// larger share of the jaw motion than its upper twin.
TEST(MouthCut, SplitWrapNodesFollowTheBoneOfTheirSide) {
  const CutHead& h = cut_template();
  ASSERT_TRUE(h.cut.applied);
  const lhm::TetLayers& t = h.model.tets;
  const int N0 = small_template().tets.mesh.num_nodes();
  ASSERT_EQ(t.lip_side.size(), t.mesh.num_nodes());
  SkullConstraintOptions clamped;
  clamped.lip_release = 0.0;  // the drum's split nodes stay on their bones
  const SkullConstraints skull = build_skull_constraints(h.model, clamped);
  int pairs = 0;
  for (int c = N0; c < t.mesh.num_nodes(); ++c) {
    if (t.node_class[c] == lhm::kFreeNode) continue;
    for (int n = 0; n < t.mesh.num_nodes(); ++n) {
      if (n == c || t.mesh.V.row(n) != t.mesh.V.row(c) || t.lip_side[n] * t.lip_side[c] >= 0) continue;
      const int lower = t.lip_side[n] < 0 ? n : c, upper = t.lip_side[n] < 0 ? c : n;
      EXPECT_EQ(t.node_class[lower], lhm::kMandibleNode) << "node " << lower;
      EXPECT_EQ(t.node_class[upper], lhm::kCraniumNode) << "node " << upper;
      EXPECT_GT(skull.jaw_fraction[lower], skull.jaw_fraction[upper]) << "nodes " << lower << ", " << upper;
      ++pairs;
    }
  }
  std::printf("split skull-wrap pairs: %d, reclassified wrap nodes: %d\n", pairs, h.cut.reclassified_wrap_nodes);
  EXPECT_GT(pairs, 0);
  EXPECT_GT(h.cut.reclassified_wrap_nodes, 0);
  // A closed model has no sides: the blend is the one of before (the closed model's constraints).
  EXPECT_EQ(small_template().tets.lip_side.size(), 0);
}

// The cut is a model option applied on load (lhm::apply_model_options): off leaves the model as
// it is, on cuts it, twice is refused; the template cache keeps the closed model on disk and the
// cut model's activation in its own file.
TEST(MouthCut, ModelOptionsApplyTheCutOnLoad) {
  lhm::HeadModel m = small_template();
  EXPECT_TRUE(lhm::apply_model_options(m, {}).empty());
  EXPECT_EQ(m.tets.mesh.num_nodes(), small_template().tets.mesh.num_nodes());
  const Json applied = lhm::apply_model_options(m, lhm::ModelOptions{true});
  ASSERT_TRUE(applied.contains("mouth_cut"));
  EXPECT_TRUE(applied["mouth_cut"]["applied"].get<bool>());
  EXPECT_EQ(m.tets.mesh.T, cut_template().model.tets.mesh.T);  // deterministic
  EXPECT_EQ(m.tets.node_class, cut_template().model.tets.node_class);
  EXPECT_THROW(lhm::apply_model_options(m, lhm::ModelOptions{true}), std::invalid_argument);
  EXPECT_EQ(activation_file_name({}), "activation.h5");
  EXPECT_EQ(activation_file_name(lhm::ModelOptions{true}), "activation-mouth-cut.h5");
  const std::filesystem::path cache = std::filesystem::temp_directory_path() / ("softdeca-mouth-cut-" + std::to_string(::getpid()));
  std::filesystem::remove_all(cache);
  lhm::TemplateOptions closed;
  closed.level = 3;
  closed.layers = 1;
  lhm::replace_model(small_template(), cache, lhm::template_key(closed));  // as cached_template writes it
  Json info;
  const lhm::HeadModel loaded = cached_template(3, 1, cache, "test", lhm::ModelOptions{true}, &info);
  EXPECT_EQ(loaded.tets.mesh.T, cut_template().model.tets.mesh.T);
  EXPECT_TRUE(info["mouth_cut"]["applied"].get<bool>());
  EXPECT_EQ(lhm::load_model(cache).tets.mesh.num_nodes(), small_template().tets.mesh.num_nodes());  // closed on disk
  set_activation_cache_file({});
  std::filesystem::remove_all(cache);
}

TEST(MouthCut, WithoutLipLandmarksTheMeshStaysClosed) {
  lhm::HeadModel m = small_template();
  m.landmarks.erase(std::remove_if(m.landmarks.begin(), m.landmarks.end(),
                                   [](const lhm::Landmark& l) { return l.name == "lower_lip"; }),
                    m.landmarks.end());
  const lhm::MouthCut cut = lhm::cut_mouth(m);
  EXPECT_FALSE(cut.applied);
  EXPECT_FALSE(cut.note.empty());
  EXPECT_EQ(m.tets.mesh.T, small_template().tets.mesh.T);
  EXPECT_EQ(m.tets.mesh.V.rows(), small_template().tets.mesh.V.rows());
}

TEST(MouthCut, JawAndSmileSolvesOnTheCutMeshConvergeValid) {
  PetscSession petsc;
  const CutHead& h = cut_template();
  ASSERT_TRUE(h.cut.applied);
  HeadSolver solver(h.model, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const int N0 = small_template().tets.mesh.num_nodes();
  for (const char* text : {"jawOpen=1", "mouthSmileLeft=1"}) {
    SCOPED_TRACE(text);
    const SampleResult r = solver.solve({}, lhm::parse_weights(text, "test"));
    EXPECT_TRUE(r.stats.converged) << r.stats.snes_reason;
    EXPECT_TRUE(r.stats.valid) << r.stats.start_note;
    EXPECT_EQ(r.stats.inverted_tets, 0);
    EXPECT_GT(r.stats.min_det_F, 0.0);
    // A copy and its original sit at the same rest position; the cut lets them part.
    const RowMatX3d x = solver.node_positions();
    double gap = 0.0;
    for (int c = N0; c < h.model.tets.mesh.num_nodes(); ++c)
      for (int n = 0; n < N0; ++n)
        if (h.model.tets.mesh.V.row(n) == h.model.tets.mesh.V.row(c)) gap = std::max(gap, (x.row(n) - x.row(c)).norm());
    std::printf("%s on the cut L3-K1 mesh: %d Newton its, min det F %.3f, largest gap between node copies %.3f mm\n",
                text, r.stats.newton_iterations, r.stats.min_det_F, gap);
    EXPECT_GT(gap, 0.1);
  }
}
