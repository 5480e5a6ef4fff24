#pragma once
#include "core/mesh.hpp"

namespace softdeca::lhm {

/// Unit icosphere: an icosahedron subdivided `level` times (each triangle into 4), vertices
/// projected to the unit sphere. #V = 10 * 4^level + 2 (level 4: 2562), #F = 20 * 4^level.
/// Deterministic; faces are outward (counter-clockwise seen from outside).
TriMesh icosphere(int level);

}  // namespace softdeca::lhm
