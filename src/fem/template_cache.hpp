#pragma once
// The template head at a resolution, cached on disk for the benchmarks and studies (`softdeca
// bench`, `softdeca study`): CACHE/model.h5 is reused when it holds that level and layer count,
// else the template is built and written there; the activation cache (CACHE/activation.h5,
// fem/activation.hpp) follows it, so a repeated run skips the template and the activation.
#include <filesystem>
#include <string>

#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// The template at wrap level `level` with `layers` tet layers per tissue; `cache` may be empty
/// (built every time, no activation file). `who` names the caller in log lines.
lhm::HeadModel cached_template(int level, int layers, const std::filesystem::path& cache, const std::string& who);

}  // namespace softdeca::fem
