#include "fem/template_cache.hpp"

#include "core/error.hpp"
#include "core/log.hpp"
#include "fem/activation.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/template_key.hpp"

namespace softdeca::fem {

std::string activation_file_name(const lhm::ModelOptions& options) {
  return options.mouth_cut ? "activation-mouth-cut.h5" : "activation.h5";
}

lhm::HeadModel closed_template(const lhm::TemplateOptions& options, const std::filesystem::path& cache,
                               const std::string& who, bool* loaded) {
  const std::string key = lhm::template_key(options);
  if (loaded) *loaded = false;
  if (!cache.empty()) {
    std::string why;
    if (auto m = lhm::load_keyed_model(cache, key, &why)) {
      if (m->level == options.level && m->tets.layers_per_tissue == options.layers) {
        if (loaded) *loaded = true;
        return std::move(*m);
      }
      why = "level " + std::to_string(m->level) + ", " + std::to_string(m->tets.layers_per_tissue) + " layers";
    }
    if (std::filesystem::exists(cache / "model.h5"))
      log::warn("%s: template cache %s not used (%s): rebuilding", who.c_str(), cache.c_str(), why.c_str());
  }
  log::info("%s: building the template (level %d, %d layers)", who.c_str(), options.level, options.layers);
  lhm::HeadModel m = lhm::build_template(options);
  // Write-then-rename with the key: readers and concurrently writing ranks never see a
  // half-written file or a file without its key.
  if (!cache.empty()) lhm::replace_model(m, cache, key);
  return m;
}

lhm::HeadModel cached_template(int level, int layers, const std::filesystem::path& cache, const std::string& who,
                               const lhm::ModelOptions& options, Json* applied) {
  lhm::TemplateOptions template_options;
  template_options.level = level;
  template_options.layers = layers;
  lhm::HeadModel m = closed_template(template_options, cache, who);
  const Json a = lhm::apply_model_options(m, options);
  if (applied) *applied = a;
  set_activation_cache_file(cache.empty() ? std::filesystem::path() : cache / activation_file_name(options));
  return m;
}

}  // namespace softdeca::fem
