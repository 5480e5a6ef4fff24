// write_model_folder(): the files of a model folder (see model_folder.hpp).
#include "lhm/model_folder.hpp"

#include <unistd.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/mesh_io.hpp"
#include "lhm/gltf.hpp"
#include "lhm/template_key.hpp"
#include "lhm/tet_layers.hpp"

namespace softdeca::lhm {
namespace {

/// The skull with its faces reordered by part (part of a face = part of its first vertex), so
/// that each part is one OBJ group.
void write_skull_obj(const std::filesystem::path& path, const HeadModel& m) {
  const auto& names = kSkullPartNames;
  TriMesh sorted = m.skull;
  std::vector<int> order(m.skull.num_faces());
  std::iota(order.begin(), order.end(), 0);
  auto part = [&](int f) { return m.skull_part[m.skull.F(f, 0)]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return part(a) < part(b); });
  std::vector<ObjGroup> groups;
  for (std::size_t i = 0; i < order.size(); ++i) {
    sorted.F.row(i) = m.skull.F.row(order[i]);
    const int p = part(order[i]);
    if (groups.empty() || groups.back().name != names[p]) groups.push_back({names[p], static_cast<int>(i), 0});
    ++groups.back().num_faces;
  }
  write_obj(path, sorted, groups);
}

void write_tets_vtu(const std::filesystem::path& path, const TetLayers& t) {
  const Eigen::VectorXd vol = tet_volumes(t.mesh), q = tet_mean_ratio(t.mesh);
  auto field = [](const char* name, const auto& v) {
    VtuField f{name, 1, {}};
    for (Eigen::Index i = 0; i < v.size(); ++i) f.values.push_back(static_cast<double>(v[i]));
    return f;
  };
  VtuField fibre{"fibre", 3, std::vector<double>(t.fibre.data(), t.fibre.data() + t.fibre.size())};
  write_vtu(path, t.mesh,
            {field("region", t.region), field("muscle", t.muscle), field("layer", t.layer), field("volume", vol),
             field("quality", q), fibre},
            {field("node_class", t.node_class)});
}

}  // namespace

void write_model_folder(const HeadModel& model, const std::filesystem::path& dir) {
  save_model(model, dir);
  write_obj(dir / "skin.obj", model.skin);
  write_obj(dir / "eyes.obj", model.eyes);
  write_skull_obj(dir / "skull.obj", model);
  std::vector<ObjGroup> muscles;
  for (const auto& m : model.muscle_table) muscles.push_back({m.name, m.first_face, m.num_faces});
  write_obj(dir / "muscles.obj", model.muscles, muscles);
  write_obj(dir / "skin_wrap.obj", model.skin_wrap);
  write_obj(dir / "muscle_wrap.obj", model.muscle_wrap);
  write_obj(dir / "skull_wrap.obj", model.skull_wrap);
  write_tets_vtu(dir / "tets.vtu", model.tets);
  write_rig_glb(dir / "skin.glb", model.skin, model.blendshapes);
}

void replace_model(const HeadModel& model, const std::filesystem::path& dir, const std::string& template_key) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  // Staged inside DIR: same file system, so the rename below is atomic.
  std::random_device rd;
  const fs::path staging = dir / (".staging-" + std::to_string(::getpid()) + "-" + std::to_string(rd() % 100000));
  struct RemoveStaging {
    const fs::path& path;
    ~RemoveStaging() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } cleanup{staging};
  fs::create_directories(staging);
  save_model(model, staging);
  if (!template_key.empty()) store_template_key(staging, template_key);
  fs::rename(staging / "model.h5", dir / "model.h5");
}

}  // namespace softdeca::lhm
