#include "core/error_stats.hpp"

#include <algorithm>
#include <cmath>

namespace softdeca {

Json ErrorStats::json() const { return {{"mean_mm", mean}, {"p95_mm", p95}, {"max_mm", max}, {"count", count}}; }

ErrorStats error_stats(std::vector<double> d) {
  ErrorStats s;
  s.count = static_cast<long long>(d.size());
  if (d.empty()) return s;
  double sum = 0.0;
  for (double x : d) sum += x;
  s.mean = sum / static_cast<double>(d.size());
  // Nearest rank: the smallest value with at least 95 % of the values at or below it.
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(d.size())));
  const std::size_t k = std::max<std::size_t>(rank, 1) - 1;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
  s.p95 = d[k];
  s.max = *std::max_element(d.begin(), d.end());
  return s;
}

}  // namespace softdeca
