// The jaw's share t on the skull wrap (fem/skull_constraints.hpp, step 1 "seam blend"), on the
// template at level 3 with one layer per tissue: t in [0, 1], 1 on the mandible and 0 on the
// cranium farther than the band from the seam, the per-edge step bounded by the smoothstep's
// slope in rings (seam_metric "wrap_edges", the default), the former straight-distance blend
// reproduced by seam_metric "euclidean", and a bad seam_metric an input error naming the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <deque>
#include <toml++/toml.h>
#include <vector>

#include "core/error.hpp"
#include "fem/head_scene.hpp"
#include "fem/skull_constraints.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

const lhm::HeadModel& small_template() { return fixtures::template_model(3, 1); }

bool on_wrap(const lhm::HeadModel& m, int n) { return m.tets.node_class[n] != lhm::kFreeNode; }

/// Wrap edges: tet edges whose two nodes are skull-wrap nodes (written out again here).
std::vector<std::pair<int, int>> wrap_edges(const lhm::HeadModel& m) {
  std::vector<std::pair<int, int>> e;
  const RowMatX4i& T = m.tets.mesh.T;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        if (on_wrap(m, T(t, a)) && on_wrap(m, T(t, b))) e.emplace_back(std::min(T(t, a), T(t, b)), std::max(T(t, a), T(t, b)));
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

/// Rings from every node to the nearest node of class `cls` along `edges` (INT_MAX: none).
std::vector<int> rings_to_class(const lhm::HeadModel& m, const std::vector<std::pair<int, int>>& edges, int cls) {
  const Eigen::Index N = m.tets.mesh.V.rows();
  std::vector<std::vector<int>> nb(static_cast<std::size_t>(N));
  for (const auto& [a, b] : edges) {
    nb[static_cast<std::size_t>(a)].push_back(b);
    nb[static_cast<std::size_t>(b)].push_back(a);
  }
  std::vector<int> k(static_cast<std::size_t>(N), INT_MAX);
  std::deque<int> q;
  for (Eigen::Index n = 0; n < N; ++n)
    if (m.tets.node_class[n] == cls) k[static_cast<std::size_t>(n)] = 0, q.push_back(static_cast<int>(n));
  for (; !q.empty(); q.pop_front())
    for (int j : nb[static_cast<std::size_t>(q.front())])
      if (k[static_cast<std::size_t>(j)] == INT_MAX) k[static_cast<std::size_t>(j)] = k[static_cast<std::size_t>(q.front())] + 1, q.push_back(j);
  return k;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

}  // namespace

TEST(SeamShare, RangeOneOnTheMandibleZeroOnTheCraniumAwayFromTheSeam) {
  const lhm::HeadModel& m = small_template();
  ASSERT_EQ(SkullConstraintOptions{}.seam_metric, SeamMetric::kWrapEdges);  // the default
  // seam_band 2: at level 3 (15 mm edges) the mandible is only a few rings across.
  SkullConstraintOptions o;
  o.seam_band = 2.0;
  o.seam_width = 0.0;  // the band in edges alone (SeamWidthIsAFloorInMm: the mm floor)
  o.lip_release = 0.0;  // the model's wrap classes, no node freed under the lips
  const SkullConstraints c = build_skull_constraints(m, o);
  EXPECT_EQ(c.seam_metric, "wrap_edges");
  EXPECT_EQ(c.seam_band, 2.0);
  const auto edges = wrap_edges(m);
  const std::vector<int> to_cranium = rings_to_class(m, edges, lhm::kCraniumNode);
  const std::vector<int> to_mandible = rings_to_class(m, edges, lhm::kMandibleNode);
  int far_mandible = 0, far_cranium = 0, blended = 0;
  for (Eigen::Index n = 0; n < m.tets.mesh.V.rows(); ++n) {
    const double t = c.jaw_fraction[n];
    EXPECT_GE(t, 0.0) << n;
    EXPECT_LE(t, 1.0) << n;
    if (!on_wrap(m, static_cast<int>(n))) {
      EXPECT_EQ(t, 0.0) << "free node " << n;
      continue;
    }
    const std::size_t i = static_cast<std::size_t>(n);
    // s = +-(k - 1/2) >= B: outside the band, the bone's own share exactly.
    if (m.tets.node_class[n] == lhm::kMandibleNode && to_cranium[i] - 0.5 >= o.seam_band) {
      EXPECT_EQ(t, 1.0) << n;
      ++far_mandible;
    }
    if (m.tets.node_class[n] == lhm::kCraniumNode && to_mandible[i] - 0.5 >= o.seam_band) {
      EXPECT_EQ(t, 0.0) << n;
      ++far_cranium;
    }
    // the formula itself, from this test's own rings
    const double s = m.tets.node_class[n] == lhm::kMandibleNode ? to_cranium[i] - 0.5 : -(to_mandible[i] - 0.5);
    EXPECT_NEAR(t, smoothstep((s + o.seam_band) / (2.0 * o.seam_band)), 1e-12) << n;
    blended += t > 0.0 && t < 1.0;
  }
  EXPECT_GT(far_mandible, 3);
  EXPECT_GT(far_cranium, 100);
  EXPECT_EQ(blended, c.blended_nodes);
  EXPECT_GT(blended, 10);
}

TEST(SeamShare, PerEdgeStepBoundedInRingsNotByEdgeLength) {
  const lhm::HeadModel& m = small_template();
  const auto edges = wrap_edges(m);
  auto max_step = [&](const SkullConstraints& c) {
    double step = 0.0;
    for (const auto& [a, b] : edges) step = std::max(step, std::abs(c.jaw_fraction[a] - c.jaw_fraction[b]));
    return step;
  };
  for (double band : {2.0, 6.0, 10.0}) {
    SkullConstraintOptions rings, straight;
    rings.seam_band = straight.seam_band = band;
    rings.seam_width = straight.seam_width = 0.0;
    rings.lip_release = straight.lip_release = 0.0;
    straight.seam_metric = SeamMetric::kEuclidean;
    const SkullConstraints r = build_skull_constraints(m, rings), e = build_skull_constraints(m, straight);
    // smoothstep's slope is at most 3/2 and s changes by at most 1 per ring: |dt| <= 3 / (4 B).
    EXPECT_LE(max_step(r), 0.75 / band + 1e-12) << band;
    EXPECT_NEAR(r.max_edge_share_step, max_step(r), 1e-12);
    std::printf("seam_band %g at L3-K1: largest share step per wrap edge: rings %.3f, straight distance %.3f\n", band,
                max_step(r), max_step(e));
  }
}

// B = max(seam_band, seam_width / h): the band is at least seam_width mm wide whatever the level's
// edge length h (L3 15 mm, L4 7.65, L5 3.87), and never narrower than seam_band edges.
TEST(SeamShare, SeamWidthIsAFloorInMm) {
  const lhm::HeadModel& m = small_template();
  const SkullConstraintOptions defaults;
  const SkullConstraints d = build_skull_constraints(m, defaults);
  ASSERT_GT(d.edge_length, 0.0);
  EXPECT_EQ(d.seam_band, std::max(defaults.seam_band, defaults.seam_width / d.edge_length));
  EXPECT_EQ(d.seam_band, defaults.seam_band) << "at L3 the 45 mm floor is below 6 edges, h = " << d.edge_length;
  SkullConstraintOptions wide, same;
  wide.seam_band = 2.0;
  wide.seam_width = 8.0 * d.edge_length;  // the floor wins: 8 edges
  same.seam_band = 8.0;
  same.seam_width = 0.0;
  const SkullConstraints w = build_skull_constraints(m, wide), s = build_skull_constraints(m, same);
  EXPECT_NEAR(w.seam_band, 8.0, 1e-12);
  EXPECT_LT((w.jaw_fraction - s.jaw_fraction).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(w.blended_nodes, s.blended_nodes);
  SkullConstraintOptions bad;
  bad.seam_width = -1.0;
  try {
    build_skull_constraints(m, bad, "t.toml");
    ADD_FAILURE() << "seam_width -1 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "seam_width");
  }
}

TEST(SeamShare, EuclideanIsTheFormerStraightDistanceBlend) {
  const lhm::HeadModel& m = small_template();
  SkullConstraintOptions o;
  o.seam_metric = SeamMetric::kEuclidean;
  o.lip_release = 0.0;
  const SkullConstraints c = build_skull_constraints(m, o);
  EXPECT_EQ(c.seam_metric, "euclidean");
  const RowMatX3d& X = m.tets.mesh.V;
  const double h = c.edge_length, w = o.seam_band * h;
  for (Eigen::Index n = 0; n < X.rows(); ++n) {
    const int cls = m.tets.node_class[n];
    if (cls == lhm::kFreeNode) continue;
    const int other = cls == lhm::kMandibleNode ? lhm::kCraniumNode : lhm::kMandibleNode;
    double d = INFINITY;
    for (Eigen::Index j = 0; j < X.rows(); ++j)
      if (m.tets.node_class[j] == other) d = std::min(d, (X.row(j) - X.row(n)).norm());
    const double s = cls == lhm::kMandibleNode ? d - h / 2 : -(d - h / 2);
    EXPECT_NEAR(c.jaw_fraction[n], smoothstep((s + w) / (2 * w)), 1e-12) << n;
  }
}

TEST(SeamShare, BadSeamMetricIsAnInputErrorNamingTheKey) {
  const std::string scene = "kind = \"head\"\nweights = \"jawOpen=1\"\n[head]\nmodel = \"template\"\n[skull]\n";
  for (const char* bad : {"seam_metric = \"geodesic\"", "seam_metric = 3", "seam_metric = \"\""}) {
    try {
      parse_head_scene(toml::parse(scene + bad + "\n"), "t.toml");
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "t.toml") << bad;
      EXPECT_EQ(e.field(), "skull.seam_metric") << bad;
    }
  }
  for (const char* good : {"wrap_edges", "euclidean"}) {
    const HeadScene sc = parse_head_scene(toml::parse(scene + "seam_metric = \"" + good + "\"\n"), "t.toml");
    EXPECT_STREQ(seam_metric_name(sc.skull.seam_metric), good);
  }
}
