#pragma once
// Range checks of numeric command-line options, done first in a command's callback (before any
// file is read or written): InputError("", "--level", "got 9, expected level in 1..6") -> exit 2.
// An option that sets a scene key (template level, layers, skin edge) uses that key's declared
// range (fem/parameters.hpp); the options only the CLI has are declared here.
#include <string>

#include "fem/parameters.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::cli {

/// `value` when the declared key `p` accepts it; InputError("", option, "got V, expected RANGE").
inline double check_option(const fem::Param& p, double value, const std::string& option) {
  return p.check(value, "", option);
}

/// The numeric options only the CLI has (defaults from lhm::FitOptions{} where it holds them).
inline const fem::Param& fit_centres_option() {
  static const fem::Param p = fem::integer_param("fit", "centres", lhm::FitOptions{}.max_centres, 10, 5000,
                                                 "softdeca fit --centres", "RBF centres subsampled from the skin");
  return p;
}
inline const fem::Param& fit_min_thickness_option() {
  static const fem::Param p =
      fem::real_param("fit", "min_thickness", "mm", lhm::FitOptions{}.min_thickness_mm, 0, true, 5, false,
                      "softdeca fit --min-thickness", "minimum thickness between consecutive wraps");
  return p;
}
inline const fem::Param& identity_count_option() {
  static const fem::Param p =
      fem::integer_param("identity", "count", 1, 1, 10000, "softdeca identity --count", "identities sampled");
  return p;
}

}  // namespace softdeca::cli
