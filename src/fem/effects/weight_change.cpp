// Effect "weight-change": growth (or loss) of the fat. Every fat tet e gets the rest volume
// factor c_e = fat_volume_factor * region_factor[region(e)] (face regions: face_regions.hpp; a
// region not listed: 1) as an isotropic rest-shape change
//     A_e(s) = c_e^(s/3) I          (det A_e = c_e^s; multiplied into the rest transform)
// so the stress-free fat is c_e times its volume; the muscle layer and the skull wrap hold it,
// so the equilibrium fat volume lands near, not exactly at, the target sum_e c_e V_e (measured:
// docs/fem-head.md, "Effects"). Factors in [0.7, 1.5] (declared keys, fem/parameters.cpp).
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"

#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "fem/parameters.hpp"

namespace softdeca::fem {
namespace {

class WeightChange : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    const TetMesh& m = p.model.mesh;
    for (int e = 0; e < m.num_tets(); ++e)
      if (p.head.tets.region[e] == lhm::kFat) {
        fat_tets_.push_back(e);
        volume_.push_back(tet_signed_volume(m.V.row(m.T(e, 0)), m.V.row(m.T(e, 1)), m.V.row(m.T(e, 2)), m.V.row(m.T(e, 3))));
      }
  }

  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const WeightChangeSettings& cfg = s.materials.weight_change;
    const Param& range = scene_parameter("weight_change", "fat_volume_factor");
    range.check(cfg.fat_volume_factor, "materials", "weight_change.fat_volume_factor");
    std::vector<double> by_region(face_region_names().size(), 1.0);
    const Param& region_range = scene_parameter("weight_change.regions", "REGION");
    for (const auto& [name, f] : cfg.region_factor)
      by_region[face_region_index(name, "materials", "weight_change.regions")] =
          region_range.check(f, "materials", "weight_change.regions." + name);
    if (!cfg.region_factor.empty() && !regions_) regions_ = face_regions(p.head);  // once per identity
    settings_ = cfg;
    log_third_.assign(fat_tets_.size(), 0.0);
    double grown = 0.0, rest = 0.0;
    for (std::size_t i = 0; i < fat_tets_.size(); ++i) {
      const double c = cfg.fat_volume_factor * (cfg.region_factor.empty() ? 1.0 : by_region[regions_->tet[fat_tets_[i]]]);
      log_third_[i] = std::log(c) / 3.0;
      grown += c * volume_[i];
      rest += volume_[i];
    }
    target_factor_ = rest > 0 ? grown / rest : 1.0;
  }

  void apply(double s, HeadProblem& p) override {
    for (std::size_t i = 0; i < fat_tets_.size(); ++i)
      if (log_third_[i] != 0.0) p.model.rest_transform[fat_tets_[i]] *= std::exp(s * log_third_[i]);
  }
  bool uses_rest_transform() const override { return true; }

  Json report() const override {
    Json j = {{"fat_volume_factor", settings_.fat_volume_factor},
              {"target_fat_volume_factor", target_factor_},  // sum c_e V_e / sum V_e over fat tets
              {"fat_tets", static_cast<long long>(fat_tets_.size())}};
    Json r = Json::object();
    for (const auto& [name, f] : settings_.region_factor) r[name] = f;
    j["regions"] = r;
    return j;
  }

 private:
  std::vector<int> fat_tets_;
  std::vector<double> volume_;     ///< rest volume per fat tet (mm^3)
  std::vector<double> log_third_;  ///< log(c_e) / 3 per fat tet
  std::optional<FaceRegions> regions_;
  WeightChangeSettings settings_;
  double target_factor_ = 1.0;
};

}  // namespace

std::unique_ptr<HeadEffect> make_weight_change_effect() { return std::make_unique<WeightChange>(); }

}  // namespace softdeca::fem
