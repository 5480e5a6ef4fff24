// Effect "jaw": the mandible nodes of the skull wrap follow the rigid jaw motion of the jaw
// weights (fem/jaw.hpp), ramped by the load parameter s. Without this effect they stay at rest.
#include "fem/effects/effect.hpp"
#include "fem/jaw.hpp"

namespace softdeca::fem {
namespace {

class Jaw : public HeadEffect {
 public:
  void begin_sample(HeadProblem&, const SampleSetup& s) override { weights_ = s.weights; }
  void apply(double s, HeadProblem& p) override {
    const RigidMotion motion = jaw_motion(p.head, weights_, s);
    const RowMatX3d& X = p.model.mesh.V;
    for (int n : p.mandible_nodes) {
      const Eigen::Vector3d d = motion.apply(X.row(n).transpose()) - X.row(n).transpose();
      p.model.prescribed_u.segment<3>(3 * n) = d;
    }
  }

 private:
  std::array<double, 52> weights_{};
};

}  // namespace

std::unique_ptr<HeadEffect> make_jaw_effect() { return std::make_unique<Jaw>(); }

}  // namespace softdeca::fem
