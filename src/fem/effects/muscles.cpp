// Effect "muscles": shape targeting. Every muscle-layer tet (not only those with a muscle id, see
// fem/activation.hpp for why) gets the rest-shape change
// A_e(s w) = exp(s sum_i w_i log S_ie) at load parameter s (activation data: fem/activation.hpp),
// i.e. the energy det(A) Psi(F A^-1) of fem/muscle_term.hpp. The activation data is computed
// (or loaded from activation_cache_file()) in build(), so scenes without muscles never pay for it.
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"

namespace softdeca::fem {
namespace {

class Muscles : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    data_ = load_or_compute_activation(p.head, activation_cache_file(), {}, &p.skull);
    for (Eigen::Index m = 0; m < data_.actuated_tets.size(); ++m)
      p.model.tet_material[data_.actuated_tets[m]] = HeadProblem::kActuatedMaterial;
  }
  void begin_sample(HeadProblem&, const SampleSetup& s) override {
    const Eigen::Index M = data_.actuated_tets.size();
    blended_log_ = RowMatX6d::Zero(M, 6);
    for (int i = 0; i < 52; ++i)
      if (s.weights[i] != 0.0) blended_log_ += s.weights[i] * data_.log_stretch[i];
  }
  // Multiplies A_e into the rest transform (identity unless another effect wrote one).
  void apply(double s, HeadProblem& p) override {
    for (Eigen::Index m = 0; m < blended_log_.rows(); ++m) {
      const Vec6 L = s * blended_log_.row(m).transpose();
      if (L.isZero(0.0)) continue;
      Mat3& A = p.model.rest_transform[data_.actuated_tets[m]];
      A = sym_exp(L) * A;
    }
  }
  bool uses_rest_transform() const override { return true; }
  Json report() const override { return data_.to_json(); }

 private:
  ActivationData data_;
  RowMatX6d blended_log_;
};

}  // namespace

std::unique_ptr<HeadEffect> make_muscles_effect() { return std::make_unique<Muscles>(); }

}  // namespace softdeca::fem
