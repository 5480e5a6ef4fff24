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

/// A skin with its morph targets read from a .glb/.gltf, converted to mm.
struct GltfRig {
  TriMesh mesh;                       ///< V #V by 3 (mm), F #F by 3
  Blendshapes targets;                ///< names (from extras.targetNames, else "target_i"), deltas #V by 3 (mm)
};
/// Read the first triangle primitive of the first mesh. Throws InputError naming the file on
/// unreadable files, missing POSITION, non-triangle primitives or malformed accessors.
GltfRig read_rig_gltf(const std::filesystem::path& path);

}  // namespace softdeca::lhm
