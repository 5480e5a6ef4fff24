#pragma once
// Published adult soft-tissue depth ranges per landmark (the table in checks.cpp: De Greef et
// al. 2006; Stephan & Simpson 2008), shared by check_model and the fit's skull placement.
#include <string>

namespace softdeca::lhm {

/// Range [lo, hi] (mm, about mean +- 2 SD) for a landmark name ("cheek_L" uses "cheek").
/// Returns false when no published figure exists for it.
bool forensic_depth_range(const std::string& landmark, double* lo, double* hi);

}  // namespace softdeca::lhm
