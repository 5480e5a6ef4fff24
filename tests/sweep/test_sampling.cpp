// Space-filling designs: Sobol (net property survives the digital shift), LHS strata, grid.
#include <gtest/gtest.h>

#include <set>

#include "sweep/sampling.hpp"

using namespace softdeca::sweep;

TEST(Sobol, UnscrambledStartsWithTheKnownPoints) {
  const Design X = sobol_points(4, 2, 0);
  // Sobol in 2-D: (0,0), (1/2,1/2), (3/4,1/4), (1/4,3/4) (+ half a 2^-32 cell).
  const double expect[4][2] = {{0, 0}, {0.5, 0.5}, {0.75, 0.25}, {0.25, 0.75}};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(X(i, j), expect[i][j], 1e-9);
}

TEST(Sobol, ScrambledPointsStayAnElementaryNet) {
  // The first 2^m points of a (digitally shifted) Sobol sequence put exactly one point in each
  // of the 2^m equal intervals of every coordinate, and one in each 2^a x 2^b box (a + b = m)
  // of the first two coordinates (t = 0 for dimensions 1 and 2).
  const int m = 6, n = 1 << m, d = 5;
  for (std::uint64_t seed : {1ull, 2ull, 12345ull}) {
    const Design X = sobol_points(n, d, seed);
    for (int j = 0; j < d; ++j) {
      std::set<int> cells;
      for (int i = 0; i < n; ++i) {
        ASSERT_GT(X(i, j), 0.0);
        ASSERT_LT(X(i, j), 1.0);
        cells.insert(static_cast<int>(X(i, j) * n));
      }
      EXPECT_EQ(static_cast<int>(cells.size()), n) << "dimension " << j << " seed " << seed;
    }
    for (int a = 0; a <= m; ++a) {
      std::set<std::pair<int, int>> boxes;
      for (int i = 0; i < n; ++i)
        boxes.insert({static_cast<int>(X(i, 0) * (1 << a)), static_cast<int>(X(i, 1) * (1 << (m - a)))});
      EXPECT_EQ(static_cast<int>(boxes.size()), n) << "a = " << a;
    }
  }
  // Different seeds give different point sets; the same seed the same.
  EXPECT_NE(sobol_points(8, 3, 1)(3, 1), sobol_points(8, 3, 2)(3, 1));
  EXPECT_EQ(sobol_points(8, 3, 7), sobol_points(8, 3, 7));
}

TEST(Sobol, MeanOfASmoothFunctionConverges) {
  // Quasi-Monte Carlo on f(x) = prod (1 + (x_j - 1/2)) / ... : integral of prod_j 2 x_j over the
  // unit cube is 1; with 1024 points the QMC error is far below the MC error 1/sqrt(n) ~ 0.03.
  const int n = 1024, d = 4;
  const Design X = sobol_points(n, d, 99);
  double mean = 0;
  for (int i = 0; i < n; ++i) {
    double f = 1;
    for (int j = 0; j < d; ++j) f *= 2 * X(i, j);
    mean += f / n;
  }
  EXPECT_NEAR(mean, 1.0, 5e-3);
}

TEST(LatinHypercube, OnePointPerStratum) {
  const int n = 37, d = 4;
  const Design X = latin_hypercube(n, d, 5);
  for (int j = 0; j < d; ++j) {
    std::set<int> strata;
    for (int i = 0; i < n; ++i) strata.insert(static_cast<int>(X(i, j) * n));
    EXPECT_EQ(static_cast<int>(strata.size()), n);
  }
  EXPECT_EQ(latin_hypercube(n, d, 5), X);
  EXPECT_NE(latin_hypercube(n, d, 6), X);
}

TEST(Grid, CellCentresLastDimensionFastest) {
  const Design X = grid_points(3, 2);
  ASSERT_EQ(X.rows(), 9);
  EXPECT_DOUBLE_EQ(X(0, 0), 1.0 / 6);
  EXPECT_DOUBLE_EQ(X(1, 1), 0.5);
  EXPECT_DOUBLE_EQ(X(8, 0), 5.0 / 6);
  EXPECT_DOUBLE_EQ(X(3, 0), 0.5);
}
