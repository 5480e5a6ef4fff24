#pragma once
// Error figures of a set of per-vertex distances (mm), shared by the trainer's metrics
// (train/metrics.hpp) and the accuracy study (fem/accuracy_study.hpp).
#include <vector>

#include "core/summary.hpp"

namespace softdeca {

/// Mean, 95th percentile (nearest rank: the ceil(0.95 n)-th smallest) and max of n distances.
struct ErrorStats {
  double mean = 0.0, p95 = 0.0, max = 0.0;
  long long count = 0;
  /// {"mean_mm", "p95_mm", "max_mm", "count"}
  Json json() const;
};
/// The figures of `d` (all zero with count 0 when `d` is empty).
ErrorStats error_stats(std::vector<double> d);

}  // namespace softdeca
