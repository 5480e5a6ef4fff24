#pragma once
// Where a command gets its template model: a model folder (--model/--template DIR) or, when
// none is given, the procedural template built in memory.
#include <string>

#include "core/log.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::cli {

inline lhm::HeadModel template_model(const std::string& dir, int level) {
  if (!dir.empty()) return lhm::load_model(dir);
  log::info("no template folder given: building the template in memory (level %d)", level);
  lhm::TemplateOptions opt;
  opt.level = level;
  return lhm::build_template(opt);
}

}  // namespace softdeca::cli
