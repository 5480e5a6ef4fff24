// softdeca blendshapes: evaluate a model's linear ARKit rig for given weights.
#include <filesystem>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "lhm/geometry.hpp"
#include "lhm/rig.hpp"

namespace softdeca::cli {

void register_blendshapes(Registrar& r) {
  static std::string model_dir, weights_text, out;
  CLI::App* sub = r.add("blendshapes", "write the linear ARKit rig's skin for given weights (OBJ)", [] {
    const auto weights = lhm::parse_weights(weights_text, "--weights");
    const std::filesystem::path out_path(out);
    if (out_path.extension() != ".obj") throw InputError(out, "--out", "expected a .obj file name");
    const lhm::HeadModel model = lhm::load_model(model_dir);
    if (model.blendshapes.deltas.size() != 52)
      throw InputError((std::filesystem::path(model_dir) / "model.h5").string(), "blendshapes",
                       "has " + std::to_string(model.blendshapes.deltas.size()) + " shapes, expected the 52 ARKit shapes");
    const std::filesystem::path dir = out_path.has_parent_path() ? out_path.parent_path() : std::filesystem::path(".");
    StagedOutput staged(dir, StagedOutput::Mode::kFilesInFolder);  // --out is a file: keep its neighbours
    TriMesh skin = model.skin;
    skin.V = lhm::linear_rig(model, weights);
    write_obj(staged.path(out_path.filename().string()), skin);
    Json w = Json::object();
    for (int i = 0; i < 52; ++i)
      if (weights[i] != 0) w[lhm::arkit_names()[i]] = weights[i];
    const Eigen::Isometry3d jaw = lhm::mandible_transform(model, weights);
    Json jaw_m = Json::array();
    for (int i = 0; i < 3; ++i) jaw_m.push_back({jaw(i, 0), jaw(i, 1), jaw(i, 2), jaw(i, 3)});
    const int self = lhm::count_self_intersections(skin);
    Json summary = {{"ok", true}, {"model", model_dir}, {"identity", model.identity}, {"output", out},
                    {"weights", w},
                    {"max_displacement_mm", (skin.V - model.skin.V).rowwise().norm().maxCoeff()},
                    {"self_intersections", self},
                    {"mandible_transform", jaw_m}};
    write_json_atomic(staged.path("summary.json"), summary);
    staged.commit();
    return kExitOk;
  });
  sub->add_option("--model", model_dir, "model folder (model.h5)")->required();
  sub->add_option("--weights", weights_text, "ARKit weights, e.g. \"jawOpen=0.6,mouthSmileLeft=1\" (0..1)")->required();
  sub->add_option("--out", out, "output .obj (summary.json is written beside it)")->required();
}

}  // namespace softdeca::cli
