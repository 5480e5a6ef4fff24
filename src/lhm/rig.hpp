#pragma once
// The procedural ARKit rig's conventions (blendshapes.cpp) and helpers beyond pipeline.hpp.
//
// Jaw conventions (mm, radians; glTF axes: +X subject's left, +Y up, +Z out of the face):
//   jawOpen = w     mandible rotated by  w * kJawOpenRadians  about model.jaw_axis through
//                   model.jaw_pivot, in the sense that moves the chin down (opening); with
//                   jaw_axis = +X this is a right-handed rotation by +angle about +X.
//   jawForward = w  mandible translated by  w * kJawForwardMm  along +Z.
//   jawLeft = w     mandible rotated by  w * kJawSideRadians  about +Y through jaw_pivot (chin
//                   moves to the subject's left, +X); jawRight: the opposite sense.
// The skin deltas of these shapes follow the rigid mandible motion, weighted by a harmonic
// "jaw weight" over the skin (1 on the lower lip and chin, 0 from the upper lip up and behind
// the rami), so the lips part at the mouth slit and the cheeks blend smoothly.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "lhm/head_model.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

inline constexpr double kJawOpenRadians = 20.0 * M_PI / 180.0;  ///< jawOpen = 1 (about 35 mm incisal opening)
inline constexpr double kJawForwardMm = 6.0;                     ///< jawForward = 1
inline constexpr double kJawSideRadians = 6.0 * M_PI / 180.0;    ///< jawLeft / jawRight = 1

/// Rigid mandible motion for the jaw weights (jawOpen, jawForward, jawLeft, jawRight) of `w`:
/// x -> T x, composed as  translate(forward) * rotate_side * rotate_open  about the pivot.
Eigen::Isometry3d mandible_transform(const HeadModel& model, const std::array<double, 52>& weights);

/// The canonical ARKit name nearest to `name` (for "did you mean" messages).
std::string nearest_arkit_name(std::string_view name);

/// Harmonic interpolation over the mesh graph (uniform Laplacian L = D - A on the edges of F):
/// solves L u = 0 at the free vertices with u = values at `fixed` (fixed[v] != 0). Vertices
/// with active[v] == 0 are held at 0 (restricts the solve to a region). returns #V
Eigen::VectorXd harmonic_field(const TriMesh& mesh, const std::vector<char>& fixed, const Eigen::VectorXd& values,
                               const std::vector<char>& active = {});

/// One mode of the identity space (identity.cpp): coefficient c moves the skin by c * sigma_mm
/// at the mode's peak; the prior is c ~ N(0, 1).
struct IdentityMode {
  std::string name;
  double sigma_mm;
  std::string description;
};
const std::vector<IdentityMode>& identity_modes();
/// Displacement of the template skin per unit coefficient of `mode` (#S by 3, mm).
RowMatX3d identity_mode_field(const HeadModel& tmpl, int mode);

/// fit_model() that also reports timings per stage ("timings_s") and fit details ("fit":
/// RBF centres and residual, skull placement per landmark, clearance pushes).
HeadModel fit_model(const HeadModel& tmpl, const TriMesh& skin, const std::string& name, const FitOptions& options,
                    Json* report);

/// Centres of the two eyeballs (left = +X first) from model.eyes; throws if the model has no eyes.
std::array<Eigen::Vector3d, 2> eyeball_centres(const HeadModel& model);

}  // namespace softdeca::lhm
