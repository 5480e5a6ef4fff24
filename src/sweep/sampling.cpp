#include "sweep/sampling.hpp"

#include <boost/random/sobol.hpp>
#include <numeric>
#include <vector>

#include "sweep/hash.hpp"

namespace softdeca::sweep {

Design sobol_points(int n, int d, std::uint64_t seed) {
  Design X(n, d);
  if (n == 0 || d == 0) return X;
  boost::random::sobol_engine<std::uint32_t, 32> engine(static_cast<std::size_t>(d));
  std::vector<std::uint32_t> shift(d, 0u);
  if (seed != 0) {
    Stream rng(seed);
    for (auto& s : shift) s = static_cast<std::uint32_t>(rng.next_u64() >> 32);
  }
  // boost's engine starts at the point after the origin; start at the origin instead so that the
  // first 2^m points form a net.
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) {
      const std::uint32_t x = (i == 0 ? 0u : engine()) ^ shift[j];
      X(i, j) = (static_cast<double>(x) + 0.5) * 0x1.0p-32;
    }
  }
  return X;
}

Design latin_hypercube(int n, int d, std::uint64_t seed) {
  Design X(n, d);
  Stream rng(seed);
  std::vector<int> perm(n);
  for (int j = 0; j < d; ++j) {
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = n - 1; i > 0; --i)  // Fisher-Yates
      std::swap(perm[i], perm[rng.below(static_cast<std::uint64_t>(i) + 1)]);
    for (int i = 0; i < n; ++i) X(i, j) = (perm[i] + rng.uniform()) / n;
  }
  return X;
}

Design grid_points(int points, int d) {
  long long total = 1;
  for (int j = 0; j < d; ++j) total *= points;
  Design X(total, d);
  for (long long i = 0; i < total; ++i) {
    long long rest = i;
    for (int j = d - 1; j >= 0; --j) {
      X(i, j) = (rest % points + 0.5) / points;
      rest /= points;
    }
  }
  return X;
}

}  // namespace softdeca::sweep
