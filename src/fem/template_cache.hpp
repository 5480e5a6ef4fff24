#pragma once
// The template head at a resolution, cached on disk for the benchmarks and studies (`softdeca
// bench`, `softdeca study`, head scenes' `cache`): CACHE/model.h5 is reused when its stored
// template key (lhm/template_key.hpp: generator sources, level, layers, format version) is this
// build's for those options, else the template is built and written there with the key; the activation cache follows it, so a repeated
// run skips the template and the activation.
//
// Model options (lhm::ModelOptions, the mouth cut) are applied after loading: CACHE/model.h5 is
// always the closed template, and the activation of the cut model has its own file
// (activation_file_name), so one cache folder serves both without recomputing either.
#include <filesystem>
#include <string>

#include "core/summary.hpp"
#include "lhm/head_model.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

/// The activation cache's file name in a model's folder for these options: "activation.h5",
/// "activation-mouth-cut.h5" with the mouth cut.
std::string activation_file_name(const lhm::ModelOptions& options);

/// The closed template built with `options`: CACHE/model.h5 when its key matches (logged when a
/// model there is not used, and why), else built and written there. `cache` may be empty (built
/// every time); `loaded` (optional) says whether it came from the cache.
lhm::HeadModel closed_template(const lhm::TemplateOptions& options, const std::filesystem::path& cache,
                               const std::string& who, bool* loaded = nullptr);

/// The template at wrap level `level` with `layers` tet layers per tissue, with `options`
/// applied; `cache` may be empty (built every time, no activation file). `who` names the caller
/// in log lines; `applied` (optional) receives lhm::apply_model_options' summary.
lhm::HeadModel cached_template(int level, int layers, const std::filesystem::path& cache, const std::string& who,
                               const lhm::ModelOptions& options = {}, Json* applied = nullptr);

}  // namespace softdeca::fem
