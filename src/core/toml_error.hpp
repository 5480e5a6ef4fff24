#pragma once
// One message for a TOML syntax error, whichever file type it is in (scene, sweep spec, training
// config): "FILE: line L, column C: TOML syntax: what toml++ says".
#include <sstream>
#include <string>
#include <toml++/toml.h>

#include "core/error.hpp"

namespace softdeca {

inline InputError toml_syntax_error(const std::string& file, const toml::parse_error& e) {
  std::ostringstream where;
  where << "line " << e.source().begin.line << ", column " << e.source().begin.column;
  return InputError(file, where.str(), "TOML syntax: " + std::string(e.description()));
}

}  // namespace softdeca
