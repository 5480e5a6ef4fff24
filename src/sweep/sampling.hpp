#pragma once
// Space-filling designs on the unit cube [0,1)^d, mapped to parameter ranges by the spec.
#include <Eigen/Core>
#include <cstdint>

namespace softdeca::sweep {

using Design = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Scrambled Sobol points: the first `n` points of the `d`-dimensional Sobol sequence with Joe &
/// Kuo's direction numbers (boost::random::sobol_engine, new-joe-kuo-6.21201), each coordinate
/// randomised by a digital shift: x_j <- x_j XOR s_j with one random 32-bit word s_j per
/// dimension drawn from `seed` (seed 0: no shift). The shift keeps the (t,m,s)-net property and
/// makes the estimate unbiased; points are returned at the centre of their 2^-32 cell.
///   returns n by d, entries in (0, 1)
Design sobol_points(int n, int d, std::uint64_t seed);

/// Latin hypercube: each dimension is split into n equal strata, each stratum holds exactly one
/// point (a random permutation per dimension), jittered uniformly inside its stratum.
///   returns n by d, entries in [0, 1)
Design latin_hypercube(int n, int d, std::uint64_t seed);

/// Full tensor grid with `points` nodes per dimension at (i + 0.5) / points (cell centres), the
/// last dimension varying fastest.   returns points^d by d
Design grid_points(int points, int d);

}  // namespace softdeca::sweep
