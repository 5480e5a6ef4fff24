#pragma once
// One number into a std::string with a printf conversion, for tables, labels and log lines.
#include <cstdio>
#include <string>

namespace softdeca {

/// `format` (one printf conversion of a double, e.g. "%.3g") applied to `v`; at most 63 characters.
inline std::string format_value(const char* format, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

}  // namespace softdeca
