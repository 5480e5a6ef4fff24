// Effect "muscles": shape targeting. Every muscle-layer tet (not only those with a muscle id, see
// fem/activation.hpp for why) gets the rest-shape change
//     A_e(s w) = exp(s sum_i w_i log S_ie)                      (muscle layer, stiffness k_m E)
// and every fat tet the share f = materials.fat_targeting of it
//     A_e(s w) = exp(f s sum_i w_i log S_ie)                    (fat, its own passive material)
// at load parameter s (activation data: fem/activation.hpp), i.e. the energy det(A) Psi(F A^-1)
// of fem/muscle_term.hpp. f = 0: passive fat dragged by the muscle layer; f = 1: the whole soft
// tissue targets the blendshape (volumetric blendshapes, Ichim et al. 2016). The activation data
// is computed (or loaded from activation_cache_file()) in build(), so scenes without muscles
// never pay for it.
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace softdeca::fem {
namespace {

class Muscles : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    data_ = load_or_compute_activation(p.head, activation_cache_file(), {}, &p.skull);
    const Eigen::Index M = data_.targeted_tets.size();
    in_fat_.assign(static_cast<std::size_t>(M), 0);
    for (Eigen::Index m = 0; m < M; ++m) {
      const int e = data_.targeted_tets[m];
      if (p.head.tets.region[e] == lhm::kMuscleLayer) p.model.tet_material[e] = HeadProblem::kActuatedMaterial;
      else in_fat_[m] = 1;
    }
  }
  void begin_sample(HeadProblem&, const SampleSetup& s) override {
    const double f = s.materials.fat_targeting;
    if (!(f >= 0.0 && f <= 1.0))
      throw InputError("materials", "materials.fat_targeting", "expected 0 <= fat_targeting <= 1, got " + std::to_string(f));
    const Eigen::Index M = data_.targeted_tets.size();
    blended_log_ = RowMatX6d::Zero(M, 6);
    for (int i = 0; i < 52; ++i)
      if (s.weights[i] != 0.0) blended_log_ += s.weights[i] * data_.log_stretch[i];
    for (Eigen::Index m = 0; m < M; ++m)
      if (in_fat_[m]) blended_log_.row(m) *= f;
  }
  // Multiplies A_e into the rest transform (identity unless another effect wrote one).
  void apply(double s, HeadProblem& p) override {
    for (Eigen::Index m = 0; m < blended_log_.rows(); ++m) {
      const double a = p.activation_scale.empty() ? 1.0 : p.activation_scale[data_.targeted_tets[m]];  // "paralysis"
      const Vec6 L = s * a * blended_log_.row(m).transpose();
      if (L.isZero(0.0)) continue;
      Mat3& A = p.model.rest_transform[data_.targeted_tets[m]];
      A = sym_exp(L) * A;
    }
  }
  bool uses_rest_transform() const override { return true; }
  Json report() const override {
    Json j = data_.to_json();
    const long long fat = std::count(in_fat_.begin(), in_fat_.end(), 1);
    j["actuated_tets"] = static_cast<long long>(in_fat_.size()) - fat;  // muscle layer, k_m E_muscle
    j["fat_tets"] = fat;                                                // follow fat_targeting
    return j;
  }

 private:
  ActivationData data_;
  std::vector<char> in_fat_;  ///< per targeted tet: 1 for fat (follows the share fat_targeting)
  RowMatX6d blended_log_;
};

}  // namespace

std::unique_ptr<HeadEffect> make_muscles_effect() { return std::make_unique<Muscles>(); }

}  // namespace softdeca::fem
