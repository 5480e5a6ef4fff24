// softdeca train: the hypernetwork (and its MLP baseline) from sweep results; writes MODEL_DIR
// with model.sdm, summary.json and training_curve.csv (docs/training.md).
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "train/config.hpp"
#include "train/dataset.hpp"
#include "train/trainer.hpp"

namespace softdeca::cli {

void register_train(Registrar& r) {
  static std::vector<std::string> inputs;
  static std::string out, config;
  CLI::App* sub = r.add("train", "train the hypernetwork on sweep results (writes MODEL_DIR/model.sdm)", [] {
    const train::TrainConfig cfg = train::read_train_config(config);
    Timer timer;
    const train::Dataset ds = train::load_results(inputs);
    const double load_seconds = timer.seconds();
    StagedOutput staged(out);
    std::string created_by = "softdeca train";
    for (const auto& f : inputs) created_by += " " + f;
    if (!config.empty()) created_by += " --config " + config;
    train::TrainResult result = train::train_model(ds, cfg, created_by);
    result.summary["config"] = config.empty() ? Json(nullptr) : Json(config);
    result.summary["timings_s"]["load"] = load_seconds;
    train::write_model_dir(result, staged.staging());
    staged.commit();
    // Validation (used for early stopping and selection) and test (never used) separately.
    for (const char* part : {"validation", "test"}) {
      const Json& e = result.summary["errors_mm"][part];
      if (e.is_null()) {
        log::info("train: %s: no rows", part);
        continue;
      }
      log::info("train: %-10s mean / p95 / max vertex error: hypernet %.4f / %.4f / %.3f mm, baseline %.4f mm, "
                "linear rig %.4f / %.4f / %.3f mm (ratio %.3f)", part, e["hypernet"]["mean_mm"].get<double>(),
                e["hypernet"]["p95_mm"].get<double>(), e["hypernet"]["max_mm"].get<double>(),
                e["baseline"]["mean_mm"].get<double>(), e["linear"]["mean_mm"].get<double>(),
                e["linear"]["p95_mm"].get<double>(), e["linear"]["max_mm"].get<double>(),
                e["hypernet"]["mean_mm"].get<double>() / e["linear"]["mean_mm"].get<double>());
    }
    log::info("train: -> %s", out.c_str());
    return kExitOk;
  });
  sub->add_option("results", inputs, "sweep results files (.h5) of one template topology")->required();
  sub->add_option("--out", out, "model folder (model.sdm, summary.json, training_curve.csv)")->required();
  sub->add_option("--config", config, "training options (TOML; keys in docs/training.md)");
}

}  // namespace softdeca::cli
