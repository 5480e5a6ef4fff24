// softdeca export-rig MODEL_DIR --out FILE.sdrig: a head model's linear ARKit rig (neutral skin
// and 52 deltas, template topology) as an identity file of the inference library
// (docs/inference-model-format.md), for Context::set_identity / sdi_set_identity_file.
#include <filesystem>

#include <softdeca/infer/model_file.hpp>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"
#include "lhm/rig.hpp"

namespace softdeca::cli {

void register_export_rig(Registrar& r) {
  static std::string model_dir, out;
  CLI::App* sub = r.add("export-rig", "write a model's linear rig as an inference-library identity file (.sdrig)", [] {
    const std::filesystem::path out_path(out);
    if (out_path.extension() != ".sdrig") throw InputError(out, "--out", "expected a .sdrig file name");
    const lhm::HeadModel model = lhm::load_model(model_dir);
    if (model.blendshapes.deltas.size() != 52)
      throw InputError((std::filesystem::path(model_dir) / "model.h5").string(), "blendshapes",
                       "has " + std::to_string(model.blendshapes.deltas.size()) + " shapes, expected the 52 ARKit shapes");
    const Eigen::Index V = model.skin.V.rows();
    infer::IdentityFile rig;
    rig.name = model.identity;
    rig.neutral = Eigen::Map<const Eigen::VectorXd>(model.skin.V.data(), 3 * V).cast<float>();
    rig.deltas.resize(52, 3 * V);
    for (int s = 0; s < 52; ++s)
      rig.deltas.row(s) = Eigen::Map<const Eigen::RowVectorXd>(model.blendshapes.deltas[s].data(), 3 * V).cast<float>();
    const std::filesystem::path dir = out_path.has_parent_path() ? out_path.parent_path() : std::filesystem::path(".");
    StagedOutput staged(dir, StagedOutput::Mode::kFilesInFolder);  // --out is a file: keep its neighbours
    rig.write(staged.path(out_path.filename().string()).string());
    const Json summary = {{"ok", true}, {"command", "export-rig"}, {"model", model_dir}, {"identity", model.identity},
                          {"output", out}, {"vertices", V}, {"shapes", 52},
                          {"bytes", std::filesystem::file_size(staged.path(out_path.filename().string()))}};
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    return kExitOk;
  });
  sub->add_option("model", model_dir, "model folder (model.h5: template, fit or identity)")->required();
  sub->add_option("--out", out, "output identity file (.sdrig; summary.json is written beside it)")->required();
}

}  // namespace softdeca::cli
