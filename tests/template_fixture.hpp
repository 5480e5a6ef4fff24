// The procedural template as a test fixture: built once per test program and (level, layers).
#pragma once

#include <map>
#include <mutex>
#include <utility>

#include "lhm/pipeline.hpp"

namespace softdeca::fixtures {

/// The template head model at wrap `level` with `layers` tet layers per tissue, built on first use
/// and kept for the program's life (build_template is deterministic: every test sees one model).
inline const lhm::HeadModel& template_model(int level, int layers) {
  static std::map<std::pair<int, int>, lhm::HeadModel> built;
  static std::mutex guard;
  const std::lock_guard<std::mutex> lock(guard);
  auto it = built.find({level, layers});
  if (it == built.end()) {
    lhm::TemplateOptions options;
    options.level = level;
    options.layers = layers;
    it = built.emplace(std::make_pair(level, layers), lhm::build_template(options)).first;
  }
  return it->second;
}

}  // namespace softdeca::fixtures
