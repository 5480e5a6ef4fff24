#pragma once
// The skin and its ARKit rig as glTF 2.0 binary (.glb): one mesh, one primitive, 52 morph
// targets named in mesh.extras.targetNames (the convention three.js and Blender read).
// glTF is in metres: positions are written as mm / 1000 and read back as metres * 1000.
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::lhm {

/// Write `skin` with morph targets `rig` (each delta #V by 3, mm) to a .glb at `path`.
/// Throws std::runtime_error when tinygltf cannot write the file.
void write_rig_glb(const std::filesystem::path& path, const TriMesh& skin, const Blendshapes& rig);

/// Write an animation of `skin` as a .glb that glTF viewers and engines play: one morph target
/// per frame (frame positions - skin.V, mm), all weights 0 at rest, and one animation "sequence"
/// whose sampler steps the weights from frame to frame (STEP interpolation: at times[i] target i
/// has weight 1, every other 0). Target names frame_000000 ... in mesh.extras.targetNames.
///   frames  #frames entries, each #V by 3 (mm);  times  #frames increasing seconds
/// Throws std::logic_error on inconsistent sizes, std::runtime_error when the file cannot be written.
void write_animation_glb(const std::filesystem::path& path, const TriMesh& skin, const std::vector<RowMatX3d>& frames,
                         const std::vector<double>& times);

/// A skin with its morph targets read from a .glb/.gltf, converted to mm.
struct GltfRig {
  TriMesh mesh;                       ///< V #V by 3 (mm), F #F by 3
  Blendshapes targets;                ///< names (from extras.targetNames, else "target_i"), deltas #V by 3 (mm)
};
/// Read the first triangle primitive of the first mesh. Throws InputError naming the file on
/// unreadable files, missing POSITION, non-triangle primitives or malformed accessors.
GltfRig read_rig_gltf(const std::filesystem::path& path);

/// One mesh of a glTF file as written (file units, no node transforms): its triangle primitives
/// joined, one delta per morph target (names from mesh.extras.targetNames, else "target_i").
///   V #V by 3, F #F by 3, deltas[t] #V by 3
struct GltfMesh {
  std::string name;  ///< mesh.name, else the name of the first node using it, else "mesh_i"
  RowMatX3d V;
  RowMatX3i F;
  std::vector<std::string> target_names;
  std::vector<RowMatX3d> deltas;
};
/// Every mesh of a .glb/.gltf. InputError naming the file and the field on unreadable files,
/// non-triangle primitives, malformed accessors, non-finite values, primitives of one mesh with
/// different morph-target counts.
std::vector<GltfMesh> read_gltf_meshes(const std::filesystem::path& path);

}  // namespace softdeca::lhm
