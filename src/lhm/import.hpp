#pragma once
// softdeca import: the layered head model inside a rig the project did not make (a skin in its
// own topology with ARKit-named blendshapes, from glTF morph targets or a folder of OBJs).
//   read_source_rig()  every mesh of the file with its morph targets, as written (file units)
//   prepare_rig()      units -> mm, the skin picked, its shapes mapped onto the 52 ARKit names,
//                      eyeballs / teeth / gums recognised
//   import_model()     landmarks, registration of the template skin onto the rig's skin, the
//                      template's anatomy carried and fitted by fit's code path (fit_model_to),
//                      then the model in the rig's topology (its skin, its blendshapes)
// See docs/import.md.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/summary.hpp"
#include "lhm/head_model.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/registration.hpp"

namespace softdeca::lhm {

// ---- shared with fit (fit.cpp) ----

/// What fit_model_to() fits the template into.
///   skin                the closed skin of the new model (any topology)
///   warp_target         #tmpl.skin.V by 3: where each template skin vertex belongs on `skin`
///                       (fit: the new skin itself; import: the registered template skin)
///   landmark_vertices   per template landmark (same order), its vertex of `skin`
///   eyes                eyeballs to use (empty: the template's, moved by the warp)
///   transfer_blendshapes  transfer the template's rig by the warp's Jacobian (template topology only)
struct FitTarget {
  TriMesh skin;
  RowMatX3d warp_target;
  std::vector<int> landmark_vertices;
  TriMesh eyes;
  bool transfer_blendshapes = false;
};
/// fit_model()'s stages (warp, skull placement, clearance, wraps/tets/embedding, rig) on a FitTarget.
HeadModel fit_model_to(const HeadModel& tmpl, const FitTarget& target, const std::string& name,
                       const FitOptions& options, Json* report);

// ---- reading ----

/// One mesh of a rig file: its name, its triangles (file units) and one delta per morph target.
///   mesh.V #V by 3, mesh.F #F by 3; deltas[t] #V by 3
struct RigPart {
  std::string name;
  TriMesh mesh;
  std::vector<std::string> target_names;
  std::vector<RowMatX3d> deltas;
};
struct SourceRig {
  std::string file;
  std::string format;         ///< "gltf" or "obj-folder"
  std::string default_units;  ///< "m" for glTF (the format's unit), "mm" for OBJ folders
  std::vector<RigPart> parts;
};
/// Reads a .glb/.gltf (every mesh: its triangle primitives joined, morph targets named by
/// mesh.extras.targetNames, else target_i; node transforms are not applied) or a folder with
/// neutral.obj and one OBJ per shape (same vertex count; the file stem names the shape).
/// InputError naming the file on anything unreadable, non-finite or inconsistent.
SourceRig read_source_rig(const std::filesystem::path& path);

struct ImportOptions {
  std::string units;       ///< "m", "cm", "mm"; empty: the format's default
  std::string skin_mesh;   ///< name of the skin mesh; empty: the largest mesh moved by the shapes
  RegistrationOptions registration;
  FitOptions fit;
};

/// The rig in the project's units, its skin and 52 shapes chosen.
struct PreparedRig {
  TriMesh skin;             ///< mm (open at a neck cut allowed)
  Blendshapes blendshapes;  ///< the 52 ARKit names, each #skin.V by 3 (mm); missing ones zero
  TriMesh closed_skin;      ///< skin with each boundary loop closed (close_boundary_loops)
  int boundary_loops = 0;   ///< loops closed (a neck cut: 1)
  TriMesh eyes;             ///< recognised eyeballs joined, left (+X) first (may be empty)
  Json report;              ///< units, skin rule, name mapping, recognised parts
};
/// InputError (file = rig file, field named) on: no morph targets on the skin, a skin of fewer
/// than 100 vertices, an unknown --skin-mesh (the names listed), a non-manifold skin, a skin
/// whose faces intersect (also after closing its boundary loops), a head height outside
/// 100..800 mm after the unit conversion.
PreparedRig prepare_rig(const SourceRig& rig, const ImportOptions& options);

/// Landmark file: a JSON object {"nose_tip": 4841, ...}: template landmark names (see
/// docs/import.md) to vertex indices of the rig's skin. InputError on unknown names or indices
/// outside 0..num_skin_vertices-1.
std::vector<std::pair<std::string, int>> read_landmark_file(const std::filesystem::path& file, const HeadModel& tmpl,
                                                            int num_skin_vertices);

/// A closed copy of `skin`: each boundary loop (a neck cut) closed by a fan to the loop's
/// centroid (one new vertex per loop, appended after skin's vertices). `loops` receives the count.
TriMesh close_boundary_loops(const TriMesh& skin, int* loops = nullptr);

/// The rig's skin as the template's is built, for the wraps and the clearance: the faces seen
/// from outside (a ray along the vertex normal meets neither the skin nor `eyes` again), i.e.
/// without the mouth socket and the eye sockets' lining, its largest component (small unseen
/// islands filled back), each boundary loop (neck cut, mouth slit, eye openings) closed by a
/// fan. vertex_map (#skin.V) gives each skin vertex's index in the result, or -1.
TriMesh outer_skin(const TriMesh& skin, const TriMesh& eyes, std::vector<int>* vertex_map, Json* report);

/// The whole import (see the header comment); `landmarks` from read_landmark_file, or empty for
/// the automatic ones. `report` receives "registration", "landmarks", "fit" and "timings_s".
HeadModel import_model(const HeadModel& tmpl, const PreparedRig& rig,
                       const std::vector<std::pair<std::string, int>>& landmarks, const ImportOptions& options,
                       const std::string& name, Json* report);

}  // namespace softdeca::lhm
