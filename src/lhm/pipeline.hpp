#pragma once
// The LHM pipeline stages and their contracts. Each stage lives in its own .cpp in src/lhm:
//   template_geometry.cpp  build_template_geometry()   skin, eyes, skull parts, muscles, landmarks
//   wraps.cpp              build_wraps()               skin/muscle/skull wraps on one icosphere
//   tet_layers.cpp         build_tet_layers()          prisms -> conforming tets, labels, fibres
//   embedding.cpp          embed_skin()                barycentric skin embedding
//   checks.cpp             check_model()               all invariants -> JSON report
//   arkit.cpp / blendshapes.cpp / identity.cpp / rbf.cpp / fit.cpp   (rig, identities, fitting)
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::lhm {

struct TemplateOptions {
  int level = 4;         ///< icosphere subdivision level of the wraps (4: 2562 vertices)
  int layers = 2;        ///< radial tet layers per tissue layer (fat, muscle)
  double skin_edge_mm = 3.0;  ///< target edge length of the detailed skin surface
};

/// Procedural, deterministic template anatomy: fills skin, eyes, skull, skull_part, muscles,
/// muscle_table, landmarks (skin vertices + skull points), jaw_pivot, jaw_axis.
void build_template_geometry(HeadModel& model, const TemplateOptions& options);

/// Unit fibre direction of muscle `muscle` (index into model.muscle_table) near point p: the
/// tangent of the muscle's sweep (origin -> insertion; along the loop for ring muscles) at the
/// cross-section nearest p. Relies on the template's muscle vertex layout (ring-major rings of
/// 12 vertices, plus 2 cap centres for open tubes), which warps and fits preserve.
Eigen::Vector3d muscle_fibre_direction(const HeadModel& model, int muscle,
                                       const Eigen::Vector3d& p);

/// Soft-tissue depth at the named landmarks (see soft_tissue_depth in geometry.hpp for the two
/// measures): along the inward skin normal to the first skull hit (nearest bone where that ray
/// misses within 40 mm, e.g. nose_tip), and to the nearest skull point.
struct LandmarkDepth {
  std::string name;
  double along_normal = 0, nearest = 0;
  bool ray_hit = false;
};
std::vector<LandmarkDepth> landmark_tissue_depths(const HeadModel& model);

/// Shrink-wrapped icospheres of level `level` around skin, muscles and skull: fills skin_wrap,
/// muscle_wrap, skull_wrap (same F), skull_wrap_part. Guarantees no self-intersections, strict
/// nesting skull < skull_wrap < muscle_wrap < skin_wrap with at least `min_thickness_mm` between
/// consecutive wraps, and skin inside skin_wrap. The skull wrap stays at least
/// `skin_clearance_mm` below the skin along the wrap rays (so every skin vertex lies in the tets);
/// where bone comes closer to the skin than that, the bone pokes out of the skull wrap (reported
/// by check_model as skull_outside_skull_wrap).
void build_wraps(HeadModel& model, int level, double min_thickness_mm = 1.0, double skin_clearance_mm = 2.0);

/// Tetrahedral layers between the wraps (fills model.tets), `layers` per tissue layer.
void build_tet_layers(HeadModel& model, int layers);

/// Barycentric embedding of model.skin in model.tets (fills model.embedding).
void embed_skin(HeadModel& model);

/// Every invariant of DESIGN §3 measured and returned as JSON (counts per part, tet volumes and
/// quality, wrap self-intersections, nesting and minimum layer thickness, soft-tissue depth
/// percentiles and at landmarks, embedding). Sets "ok": false (and "problems": [...]) when an
/// invariant fails.
Json check_model(const HeadModel& model);

/// The template (geometry + wraps + tets + embedding + blendshapes). If `timings` is given, it
/// receives the wall time of each stage in seconds ({"geometry": s, "wraps": s, ...}).
HeadModel build_template(const TemplateOptions& options, Json* timings = nullptr);

// ---- rig (arkit.cpp, blendshapes.cpp) ----

/// The 52 canonical ARKit blendshape names in Apple's order (browDownLeft ... tongueOut).
const std::array<std::string, 52>& arkit_names();
/// Index of a name in arkit_names(); accepts eyeBlinkLeft, eyeBlink_L and EyeBlinkLeft.
/// Returns -1 if unknown.
int arkit_index(std::string_view name);
/// Parse "jawOpen=0.6,mouthSmileLeft=1" into 52 weights; InputError (file = `source`, key =
/// `field`) on unknown names or weights outside 0..1.
std::array<double, 52> parse_weights(const std::string& text, const std::string& source,
                                     const std::string& field = "weights");

/// Procedural template blendshapes (fills model.blendshapes from skin, landmarks, jaw).
void build_template_blendshapes(HeadModel& model);
/// Linear rig: skin + sum_i w_i D_i.   returns #S by 3
RowMatX3d linear_rig(const HeadModel& model, const std::array<double, 52>& weights);

// ---- identities and fitting (identity.cpp, rbf.cpp, fit.cpp) ----

/// Names of the identity shape modes, in coefficient order.
const std::vector<std::string>& identity_mode_names();
/// `count` coefficient vectors from the Gaussian prior (standard normal per mode), seeded.
std::vector<Eigen::VectorXd> sample_identities(std::uint64_t seed, int count);
/// Skin of an identity (template topology) from its coefficients (in units of sigma).
TriMesh identity_skin(const HeadModel& tmpl, const Eigen::VectorXd& coeffs);

struct FitOptions {
  int max_centres = 1500;       ///< RBF centres subsampled from the skin
  double min_thickness_mm = 1.0;
};
/// Fit the template's LHM to `skin` (template topology): RBF warp, skull placement from
/// soft-tissue depth statistics, wraps, tets, embedding, blendshape transfer, intersection
/// removal. `name` becomes model.identity.
HeadModel fit_model(const HeadModel& tmpl, const TriMesh& skin, const std::string& name,
                    const FitOptions& options = {});

}  // namespace softdeca::lhm
