#include <gtest/gtest.h>

#include "core/mesh_io.hpp"
#include "lhm/icosphere.hpp"

using namespace softdeca;

TEST(Icosphere, CountsClosedManifoldOutward) {
  for (int level = 0; level <= 4; ++level) {
    TriMesh m = lhm::icosphere(level);
    const int p = 1 << (2 * level);
    EXPECT_EQ(m.num_vertices(), 10 * p + 2);
    EXPECT_EQ(m.num_faces(), 20 * p);
    EXPECT_NO_THROW(validate_closed_manifold(m, "icosphere"));
    EXPECT_GT(enclosed_volume(m), 0.0);
    if (level == 4) EXPECT_NEAR(enclosed_volume(m), 4.0 / 3.0 * M_PI, 0.01);
  }
}
