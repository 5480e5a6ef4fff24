// softdeca eval: vertex errors of a trained model and of the linear rig against the FEM on
// held-out rows of a results file, overall and per face region, with error meshes and a chart.
#include <filesystem>
#include <string>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/summary.hpp"
#include "core/timer.hpp"
#include "train/dataset.hpp"
#include "train/metrics.hpp"
#include "train/trainer.hpp"

namespace softdeca::cli {

void register_eval(Registrar& r) {
  static std::string model_arg, results, out, rows_choice = "test";
  CLI::App* sub = r.add("eval", "errors of a trained model vs FEM and linear rig on its test rows", [] {
    namespace fs = std::filesystem;
    Timer timer;
    if (rows_choice != "test" && rows_choice != "validation" && rows_choice != "train" && rows_choice != "all")
      throw InputError("", "--rows", "'" + rows_choice + "' (expected test, validation, train or all)");
    const fs::path model_path = fs::is_directory(model_arg) ? fs::path(model_arg) / "model.sdm" : fs::path(model_arg);
    const auto model = train::load_model(model_path.string());
    const train::Dataset ds = train::load_results({results});
    if (ds.num_vertices != int(model->num_vertices()))
      throw InputError(results, "/meta/num_vertices", std::to_string(ds.num_vertices) + " (expected the model's " +
                       std::to_string(model->num_vertices()) + ")");
    if (std::size_t(ds.materials.cols()) != model->num_materials())
      throw InputError(results, "/meta/param_names", "count differs from the model's D_mat");
    std::vector<long long> rows;
    if (rows_choice == "all") {
      for (long long k = 0; k < ds.rows(); ++k) rows.push_back(k);
    } else {
      const fs::path summary_path = model_path.parent_path() / "summary.json";
      rows = train::split_rows(ds, read_json(summary_path), rows_choice, summary_path.string());
      if (rows.empty())
        throw InputError(results, "--rows", "no row of the model's " + rows_choice +
                         " identities or materials in this file (expected another --rows, or all)");
    }
    StagedOutput staged(out);
    log::info("eval: %zu rows of %s", rows.size(), results.c_str());
    Json summary = {{"ok", true}, {"model", model_path.string()}, {"results", results}, {"rows_choice", rows_choice}};
    const Json figures = train::evaluate_rows(model, ds, rows, staged.staging());
    for (const auto& [key, value] : figures.items()) summary[key] = value;
    summary["timings_s"] = {{"total", timer.seconds()}};
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    log::info("eval: mean / p95 / max vertex error: model %.4f / %.4f / %.4f mm, linear rig %.4f / %.4f / %.4f mm",
              summary["model"]["mean_mm"].get<double>(), summary["model"]["p95_mm"].get<double>(),
              summary["model"]["max_mm"].get<double>(), summary["linear"]["mean_mm"].get<double>(),
              summary["linear"]["p95_mm"].get<double>(), summary["linear"]["max_mm"].get<double>());
    return kExitOk;
  });
  sub->add_option("model", model_arg, "model folder of softdeca train (or its model.sdm)")->required();
  sub->add_option("results", results, "sweep results file (.h5)")->required();
  sub->add_option("--out", out, "output folder (summary.json, regions.csv, errors_*.ply, errors.png)")->required();
  sub->add_option("--rows", rows_choice, "test (the model's test identities and materials, never used in training or selection), "
                  "validation (its early-stopping rows), train, or all")
      ->capture_default_str();
}

}  // namespace softdeca::cli
