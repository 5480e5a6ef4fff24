#include "fem/template_cache.hpp"

#include "core/error.hpp"
#include "core/log.hpp"
#include "fem/activation.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

std::string activation_file_name(const lhm::ModelOptions& options) {
  return options.mouth_cut ? "activation-mouth-cut.h5" : "activation.h5";
}

namespace {

lhm::HeadModel closed_template(int level, int layers, const std::filesystem::path& cache, const std::string& who) {
  if (!cache.empty() && std::filesystem::exists(cache / "model.h5")) {
    try {
      lhm::HeadModel m = lhm::load_model(cache);
      if (m.level == level && m.tets.layers_per_tissue == layers) return m;
    } catch (const InputError& e) {
      log::warn("%s: cache %s not usable (%s): rebuilding", who.c_str(), cache.c_str(), e.what());
    }
  }
  lhm::TemplateOptions opt;
  opt.level = level;
  opt.layers = layers;
  log::info("%s: building the template (level %d, %d layers)", who.c_str(), level, layers);
  lhm::HeadModel m = lhm::build_template(opt);
  if (!cache.empty()) lhm::replace_model(m, cache);
  return m;
}

}  // namespace

lhm::HeadModel cached_template(int level, int layers, const std::filesystem::path& cache, const std::string& who,
                               const lhm::ModelOptions& options, Json* applied) {
  lhm::HeadModel m = closed_template(level, layers, cache, who);
  const Json a = lhm::apply_model_options(m, options);
  if (applied) *applied = a;
  set_activation_cache_file(cache.empty() ? std::filesystem::path() : cache / activation_file_name(options));
  return m;
}

}  // namespace softdeca::fem
