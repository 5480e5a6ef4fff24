// Effect "jaw": the mandible nodes of the skull wrap follow the rigid jaw motion of the jaw
// weights (fem/jaw.hpp), ramped by the load parameter s; nodes in the band around the
// cranium/mandible seam follow a share t of it (fem/skull_constraints.hpp), so the tets across the
// seam are not torn. Without this effect they stay at rest.
#include "fem/effects/effect.hpp"
#include "fem/jaw.hpp"

namespace softdeca::fem {
namespace {

class Jaw : public HeadEffect {
 public:
  void begin_sample(HeadProblem&, const SampleSetup& s) override { weights_ = s.weights; }
  void apply(double s, HeadProblem& p) override {
    if (!has_jaw_motion(weights_)) return;
    const RowMatX3d u = skull_displacements(p.head, p.skull, weights_, s);
    for (int n : p.mandible_nodes) p.model.prescribed_u.segment<3>(3 * n) = p.jaw_fraction * u.row(n).transpose();
  }

 private:
  std::array<double, 52> weights_{};
};

}  // namespace

std::unique_ptr<HeadEffect> make_jaw_effect() { return std::make_unique<Jaw>(); }

}  // namespace softdeca::fem
