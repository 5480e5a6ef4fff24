// Effect "paralysis" (facial palsy, e.g. Bell's palsy on one side): the shape targets of the
// paralysed tets are scaled down. Per tet e
//     a_e = 1 - level * max(w_side(x_e), w_muscle(e))          (problem.activation_scale)
// and the effect "muscles" targets exp(s a_e L_e) instead of exp(s L_e) (L_e: the tet's blended
// log-stretch), so a_e = 0 leaves the tet passive at its rest shape. x_e is the tet's centroid;
//     w_side = smoothstep(-b, b, x) (left, subject's left = +X), smoothstep(-b, b, -x) (right),
//              1 (both), 0 (none); b = 3 mm blends across the midline, so no crease at x = 0
//     w_muscle = 1 when the muscle owning e is listed (by its name, e.g. "zygomaticus_major_L",
//              or its group, "zygomaticus_major" = both sides), else 0. Every tet is owned by the
//              muscle with the surface vertex (HeadModel::muscles) nearest its centroid: a
//              Voronoi partition of the tissue by the muscles, since every tet targets the
//              blendshape (fem/activation.hpp), and at any resolution (coarse tets carry no
//              muscle id).
// The jaw's rigid motion is bone and stays (a paralysed face still opens the mouth); gravity
// and the passive tissue act as before, so with "gravity" a paralysed side sags.
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "fem/parameters.hpp"

namespace softdeca::fem {
namespace {

constexpr double kMidlineBlendMm = 3.0;

double smoothstep(double a, double b, double x) {
  const double u = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

class Paralysis : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    centroid_x_.resize(p.model.mesh.num_tets());
    const RowMatX3d c = tet_centroids(p.model.mesh);
    for (int e = 0; e < p.model.mesh.num_tets(); ++e) centroid_x_[e] = c(e, 0);
    // Owner muscle of every tet: the muscle whose surface vertex is nearest the centroid.
    const TriMesh& mm = p.head.muscles;
    std::vector<int> vertex_muscle(static_cast<std::size_t>(mm.num_vertices()), -1);
    const auto& table = p.head.muscle_table;
    for (std::size_t m = 0; m < table.size(); ++m)
      for (int f = table[m].first_face; f < table[m].first_face + table[m].num_faces && f < mm.num_faces(); ++f)
        for (int k = 0; k < 3; ++k) vertex_muscle[mm.F(f, k)] = static_cast<int>(m);
    std::vector<int> used;
    for (int v = 0; v < mm.num_vertices(); ++v)
      if (vertex_muscle[v] >= 0) used.push_back(v);
    owner_.assign(static_cast<std::size_t>(p.model.mesh.num_tets()), -1);
    if (used.empty()) return;
    RowMatX3d P(static_cast<Eigen::Index>(used.size()), 3);
    for (std::size_t i = 0; i < used.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = mm.V.row(used[i]);
    const Eigen::VectorXi nearest = nearest_rows(P, c);
    for (Eigen::Index e = 0; e < nearest.size(); ++e) owner_[e] = vertex_muscle[used[nearest[e]]];
  }

  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const ParalysisSettings& cfg = s.materials.paralysis;
    settings_ = cfg;
    scene_parameter("paralysis", "side").check_name(cfg.side, cfg.source, "paralysis.side");
    scene_parameter("paralysis", "level").check(cfg.level, cfg.source, "paralysis.level");
    const auto& table = p.head.muscle_table;
    std::vector<char> listed(table.size(), 0);
    for (const std::string& name : cfg.muscles) {
      bool found = false;
      for (std::size_t m = 0; m < table.size(); ++m)
        if (table[m].name == name || table[m].group == name) listed[m] = 1, found = true;
      if (!found) {
        std::string known;
        for (const auto& mu : table) known += (known.empty() ? "" : ", ") + mu.name;
        throw InputError(cfg.source, "paralysis.muscles", "unknown muscle '" + name + "' (known: " + known +
                                                              "; a group name such as 'zygomaticus_major' means both sides)");
      }
    }
    const int T = p.model.mesh.num_tets();
    p.activation_scale.assign(static_cast<std::size_t>(T), 1.0);
    paralysed_ = 0;
    mean_scale_ = 0.0;
    for (int e = 0; e < T; ++e) {
      const double x = centroid_x_[e];
      double w = cfg.side == "left"    ? smoothstep(-kMidlineBlendMm, kMidlineBlendMm, x)
                 : cfg.side == "right" ? smoothstep(-kMidlineBlendMm, kMidlineBlendMm, -x)
                 : cfg.side == "both"  ? 1.0
                                       : 0.0;
      if (owner_[e] >= 0 && listed[owner_[e]]) w = 1.0;
      p.activation_scale[e] = 1.0 - cfg.level * w;
      if (w > 0.5) ++paralysed_;
      mean_scale_ += p.activation_scale[e] / T;
    }
  }

  Json report() const override {
    return {{"side", settings_.side},          {"muscles", settings_.muscles},
            {"level", settings_.level},        {"paralysed_tets", paralysed_},
            {"mean_activation_scale", mean_scale_}, {"midline_blend_mm", kMidlineBlendMm}};
  }

 private:
  std::vector<double> centroid_x_;
  std::vector<int> owner_;  ///< per tet: owning muscle (index into muscle_table) or -1
  ParalysisSettings settings_;
  long long paralysed_ = 0;
  double mean_scale_ = 1.0;
};

}  // namespace

std::unique_ptr<HeadEffect> make_paralysis_effect() { return std::make_unique<Paralysis>(); }

}  // namespace softdeca::fem
