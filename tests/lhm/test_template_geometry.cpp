// Template anatomy invariants: closed manifold parts, no intersections, containment,
// proportions, landmarks with forensic soft-tissue depths, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "core/mesh_io.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using lhm::HeadModel;

namespace {

const HeadModel& model() {
  static const HeadModel m = [] {
    HeadModel h;
    lhm::build_template_geometry(h, lhm::TemplateOptions{});
    return h;
  }();
  return m;
}

// Faces [first, first + count) of m as a mesh of their own (vertices compacted).
TriMesh sub_mesh(const TriMesh& m, int first, int count) {
  std::map<int, int> id;
  TriMesh out;
  out.F.resize(count, 3);
  for (int f = 0; f < count; ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = m.F(first + f, k);
      auto it = id.emplace(v, static_cast<int>(id.size())).first;
      out.F(f, k) = it->second;
    }
  out.V.resize(static_cast<int>(id.size()), 3);
  for (auto [v, i] : id) out.V.row(i) = m.V.row(v);
  return out;
}

TriMesh skull_part(const HeadModel& h, int part) {
  std::vector<int> faces;
  for (int f = 0; f < h.skull.num_faces(); ++f)
    if (h.skull_part(h.skull.F(f, 0)) == part) faces.push_back(f);
  // Parts are appended in order: their faces are one consecutive range.
  EXPECT_EQ(faces.back() - faces.front() + 1, static_cast<int>(faces.size()));
  return sub_mesh(h.skull, faces.front(), static_cast<int>(faces.size()));
}

}  // namespace

TEST(TemplateGeometry, SkinClosedManifoldOutwardNoSelfIntersections) {
  const HeadModel& h = model();
  EXPECT_NO_THROW(validate_closed_manifold(h.skin, "skin"));
  EXPECT_GT(enclosed_volume(h.skin), 3.0e6);  // a head and neck: several litres
  EXPECT_EQ(lhm::count_self_intersections(h.skin), 0);
  EXPECT_GT(h.skin.num_vertices(), 5000);
}

TEST(TemplateGeometry, Proportions) {
  const HeadModel& h = model();
  const lhm::SurfaceQuery skin(h.skin);
  // Breadth: widest at the parietal level; length glabella to back; vertex to menton.
  const double breadth = 2.0 * (250.0 - skin.ray_hit({250, 20, -6}, {-1, 0, 0}, false));
  EXPECT_GT(breadth, 140.0);
  EXPECT_LT(breadth, 160.0);
  const double front = 250.0 - skin.ray_hit({0, 13, 250}, {0, 0, -1}, false);
  const double back = -250.0 + skin.ray_hit({0, 13, -250}, {0, 0, 1}, false);
  EXPECT_GT(front - back, 185.0);
  EXPECT_LT(front - back, 205.0);
  const double vertex = 250.0 - skin.ray_hit({0, 250, -5}, {0, -1, 0}, false);
  std::map<std::string, int> lm;
  for (const auto& l : h.landmarks) lm[l.name] = l.skin_vertex;
  const double menton = h.skin.V(lm.at("menton"), 1);
  EXPECT_GT(vertex - menton, 210.0);
  EXPECT_LT(vertex - menton, 232.0);
}

TEST(TemplateGeometry, SkullPartsClosedDisjointInsideSkin) {
  const HeadModel& h = model();
  ASSERT_EQ(h.skull_part.size(), h.skull.num_vertices());
  std::set<int> parts(h.skull_part.data(), h.skull_part.data() + h.skull_part.size());
  EXPECT_EQ(parts, (std::set<int>{lhm::kCranium, lhm::kMandible, lhm::kUpperTeeth, lhm::kLowerTeeth, lhm::kSpine}));
  for (int p = 0; p < lhm::kNumSkullParts; ++p) {
    const TriMesh part = skull_part(h, p);
    EXPECT_NO_THROW(validate_closed_manifold(part, "skull part " + std::to_string(p)));
    EXPECT_GT(enclosed_volume(part), 0.0) << "part " << p;
  }
  // Self-intersections of the union cover intersections between parts.
  EXPECT_EQ(lhm::count_self_intersections(h.skull), 0);
  EXPECT_FALSE(lhm::surfaces_intersect(h.skull, h.skin));
  const lhm::SurfaceQuery skin(h.skin);
  for (int v = 0; v < h.skull.num_vertices(); v += 7) ASSERT_TRUE(skin.inside(h.skull.V.row(v)));
}

TEST(TemplateGeometry, EyesInSocketsOutsideSkin) {
  const HeadModel& h = model();
  EXPECT_NO_THROW(validate_closed_manifold(h.eyes, "eyes"));
  EXPECT_FALSE(lhm::surfaces_intersect(h.eyes, h.skin));
  EXPECT_FALSE(lhm::surfaces_intersect(h.eyes, h.skull));
  const lhm::SurfaceQuery skin(h.skin), eyes(h.eyes);
  for (double s : {1.0, -1.0}) {
    const Eigen::Vector3d front(s * 32, 0, 250);
    // The eye opening: from the front, the ray meets the eyeball before any skin.
    const double te = eyes.ray_hit(front, {0, 0, -1}, false);
    const double ts = skin.ray_hit(front, {0, 0, -1}, false);
    EXPECT_GT(te, 0);
    EXPECT_LT(te, ts);
  }
}

TEST(TemplateGeometry, MouthSlitAndCavity) {
  const HeadModel& h = model();
  const lhm::SurfaceQuery skin(h.skin), skull(h.skull);
  // A ray into the mouth at the centre passes the lips (outside the skin solid for several mm)
  // and meets the skin again only at the back of the oral pocket, in front of the teeth.
  const Eigen::Vector3d o(0, -62, 250), d(0, 0, -1);
  const double t_bone = skull.ray_hit(o, d, false);
  const double z_front_lip = 250 - skin.ray_hit({0, -57, 250}, d, false);
  const double z_hit = 250 - skin.ray_hit(o, d, false);
  EXPECT_LT(z_hit, z_front_lip - 6.0);          // open for > 6 mm
  EXPECT_GT(z_hit, 250 - t_bone);               // the cavity ends in front of the bone/teeth
  // The slit is resolved: 1.5 mm above and below the centre line lie lips (inside the skin)
  // at the depth of the slit... and the centre line itself is outside.
  EXPECT_FALSE(skin.inside({0, -62, z_front_lip - 3}));
  EXPECT_TRUE(skin.inside({0, -57, z_front_lip - 3}));
}

TEST(TemplateGeometry, MusclesClosedInsideSkin) {
  const HeadModel& h = model();
  std::set<std::string> groups;
  for (const auto& m : h.muscle_table) groups.insert(m.group);
  for (const char* g : {"frontalis", "corrugator", "orbicularis_oculi", "procerus", "nasalis",
                        "levator_labii_superioris", "zygomaticus_major", "zygomaticus_minor",
                        "risorius", "buccinator", "orbicularis_oris", "depressor_anguli_oris",
                        "depressor_labii_inferioris", "mentalis", "masseter", "platysma"})
    EXPECT_TRUE(groups.count(g)) << g;
  int faces = 0;
  for (int i = 0; i < static_cast<int>(h.muscle_table.size()); ++i) {
    const auto& m = h.muscle_table[i];
    EXPECT_EQ(m.first_face, faces);
    faces += m.num_faces;
    const TriMesh tube = sub_mesh(h.muscles, m.first_face, m.num_faces);
    EXPECT_NO_THROW(validate_closed_manifold(tube, m.name));
    EXPECT_GT(enclosed_volume(tube), 0.0) << m.name;
    EXPECT_GT((m.insertion - m.origin).norm(), 5.0) << m.name;
    const Eigen::Vector3d f = lhm::muscle_fibre_direction(h, i, tube.V.row(0));
    EXPECT_NEAR(f.norm(), 1.0, 1e-9);
    if (m.side != 0) EXPECT_EQ(m.side > 0, m.origin.x() > 0) << m.name;
  }
  EXPECT_EQ(faces, h.muscles.num_faces());
  const lhm::SurfaceQuery skin(h.skin);
  for (int v = 0; v < h.muscles.num_vertices(); ++v)
    ASSERT_TRUE(skin.inside(h.muscles.V.row(v))) << v;
}

// Every muscle tube is free of self-intersections (no folds where the sweep bends or a sheet
// follows a concave skin region).
TEST(TemplateGeometry, MusclesFreeOfIntersections) {
  const HeadModel& h = model();
  for (const auto& m : h.muscle_table)
    EXPECT_EQ(lhm::count_self_intersections(sub_mesh(h.muscles, m.first_face, m.num_faces)), 0)
        << m.name;
}

// Strictly inside the skin: no muscle face crosses the skin surface (vertices inside is not
// enough: a face may span a skin fold or cavity), and each vertex keeps a clearance.
TEST(TemplateGeometry, MuscleFacesDoNotCrossSkin) {
  const HeadModel& h = model();
  const lhm::SurfaceQuery skin(h.skin);
  for (const auto& m : h.muscle_table) {
    const TriMesh tube = sub_mesh(h.muscles, m.first_face, m.num_faces);
    EXPECT_FALSE(lhm::surfaces_intersect(tube, h.skin)) << m.name;
    double clearance = 1e300;
    for (int v = 0; v < tube.num_vertices(); ++v)
      clearance = std::min(clearance, -skin.signed_distance(tube.V.row(v)));
    EXPECT_GT(clearance, 0.9) << m.name;  // the template keeps >= 1 mm
  }
  EXPECT_FALSE(lhm::surfaces_intersect(h.muscles, h.skin));
}

TEST(TemplateGeometry, LandmarksAndTissueDepths) {
  const HeadModel& h = model();
  std::map<std::string, lhm::LandmarkDepth> d;
  for (const auto& x : lhm::landmark_tissue_depths(h)) d[x.name] = x;
  const char* names[] = {"forehead", "glabella", "nasion", "rhinion", "nose_tip", "subnasale",
                         "upper_lip", "lower_lip", "chin", "menton", "cheek_L", "cheek_R",
                         "zygion_L", "zygion_R", "jaw_angle_L", "jaw_angle_R", "temple_L",
                         "temple_R", "mouth_corner_L", "mouth_corner_R", "brow_inner_L",
                         "brow_inner_R", "brow_outer_L", "brow_outer_R", "upper_lid_L",
                         "upper_lid_R", "lower_lid_L", "lower_lid_R", "eye_centre_L",
                         "eye_centre_R", "nostril_L", "nostril_R"};
  EXPECT_EQ(h.landmarks.size(), std::size(names));
  for (const char* n : names) EXPECT_TRUE(d.count(n)) << n;
  for (const auto& l : h.landmarks) {
    ASSERT_GE(l.skin_vertex, 0);
    ASSERT_LT(l.skin_vertex, h.skin.num_vertices());
    if (l.name.size() > 2 && l.name.substr(l.name.size() - 2) == "_L")
      EXPECT_GT(h.skin.V(l.skin_vertex, 0), 0.0) << l.name;
  }
  // Published adult means (Stephan & Simpson 2008; De Greef et al. 2006), generous bands.
  const std::map<std::string, std::pair<double, double>> range = {
      {"forehead", {3.5, 7}},   {"glabella", {4, 7.5}},    {"nasion", {5, 8.5}},
      {"rhinion", {1.5, 6}},    {"nose_tip", {18, 32}},    {"cheek_L", {10, 25}},
      {"cheek_R", {10, 25}},    {"zygion_L", {6, 11}},     {"zygion_R", {6, 11}},
      {"upper_lip", {9, 16}},   {"lower_lip", {9, 16}},    {"chin", {9, 13}},
      {"jaw_angle_L", {10, 22}}, {"jaw_angle_R", {10, 22}}, {"temple_L", {7, 15}},
      {"temple_R", {7, 15}}};
  for (const auto& [name, r] : range) {
    // Nose tip and rhinion: nearest bone (no bone under the tip; the normal at the narrow
    // nasal ridge passes beside the nasal bones).
    const bool nearest = name == "nose_tip" || name == "rhinion";
    const double v = nearest ? d.at(name).nearest : d.at(name).along_normal;
    EXPECT_GE(v, r.first) << name;
    EXPECT_LE(v, r.second) << name;
  }
  EXPECT_FALSE(d.at("nose_tip").ray_hit);  // no bone beneath the nose tip
}

// The cervical column is its own part below the skull base and behind the jaw: the cranium ends
// at the skull base (no cranium bone low in the neck), the spine reaches down into the neck.
TEST(TemplateGeometry, SpineBelowTheSkullBase) {
  const HeadModel& h = model();
  double cranium_lo = 1e300, spine_lo = 1e300, spine_hi = -1e300, spine_front = -1e300;
  for (int v = 0; v < h.skull.num_vertices(); ++v) {
    const double y = h.skull.V(v, 1);
    if (h.skull_part(v) == lhm::kCranium) cranium_lo = std::min(cranium_lo, y);
    if (h.skull_part(v) != lhm::kSpine) continue;
    spine_lo = std::min(spine_lo, y);
    spine_hi = std::max(spine_hi, y);
    spine_front = std::max(spine_front, h.skull.V(v, 2));
  }
  EXPECT_GT(cranium_lo, -75.0);  // the occlusal region, not the neck (was -158 with the neck)
  EXPECT_LT(spine_hi, -50.0);
  EXPECT_LT(spine_lo, -130.0);
  EXPECT_LT(spine_front, 0.0);   // behind the mandible
}

TEST(TemplateGeometry, JawPivotBetweenCondyles) {
  const HeadModel& h = model();
  EXPECT_NEAR(h.jaw_pivot.x(), 0.0, 1.0);
  EXPECT_LT(h.jaw_pivot.y(), 0.0);
  EXPECT_GT(h.jaw_pivot.y(), -40.0);
  EXPECT_NEAR(h.jaw_axis.dot(Eigen::Vector3d::UnitX()), 1.0, 1e-12);
}

TEST(TemplateGeometry, Deterministic) {
  HeadModel again;
  lhm::build_template_geometry(again, lhm::TemplateOptions{});
  const HeadModel& h = model();
  auto same = [](const TriMesh& a, const TriMesh& b) {
    return a.V.rows() == b.V.rows() && a.F.rows() == b.F.rows() && a.F == b.F &&
           std::memcmp(a.V.data(), b.V.data(), sizeof(double) * a.V.size()) == 0;
  };
  EXPECT_TRUE(same(h.skin, again.skin));
  EXPECT_TRUE(same(h.skull, again.skull));
  EXPECT_TRUE(same(h.muscles, again.muscles));
  EXPECT_TRUE(same(h.eyes, again.eyes));
  EXPECT_EQ(h.skull_part, again.skull_part);
}
