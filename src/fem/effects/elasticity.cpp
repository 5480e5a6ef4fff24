// Effect "elasticity": the passive energy of every tet. Fat tets use the fat material, muscle-layer
// tets the muscle material; tets that the "muscles" effect actuates use the muscle material with
// E scaled by the muscle strength k_m (see fem/muscle_term.hpp for why and how).
#include "fem/effects/effect.hpp"
#include "fem/material.hpp"

#include <cmath>

#include "core/error.hpp"

namespace softdeca::fem {
namespace {

class Elasticity : public HeadEffect {
 public:
  void build(HeadProblem& p) override {
    const auto& region = p.head.tets.region;
    p.model.tet_material.assign(static_cast<std::size_t>(region.size()), HeadProblem::kFatMaterial);
    for (Eigen::Index e = 0; e < region.size(); ++e)
      if (region[e] == lhm::kMuscleLayer) p.model.tet_material[e] = HeadProblem::kMuscleMaterial;
    set_materials(p, HeadMaterials{}, "defaults");
  }
  void begin_sample(HeadProblem& p, const SampleSetup& s) override { set_materials(p, s.materials, "materials"); }

 private:
  static void set_materials(HeadProblem& p, const HeadMaterials& m, const std::string& source) {
    if (!(m.muscle_strength > 0.0) || !std::isfinite(m.muscle_strength))
      throw InputError(source, "materials.muscle_strength", "must be a finite number > 0");
    MaterialParams actuated = m.muscle;
    actuated.youngs_kpa *= m.muscle_strength;
    p.model.materials = {make_material(m.fat, source, "materials.fat"),
                         make_material(m.muscle, source, "materials.muscle"),
                         make_material(actuated, source, "materials.muscle")};
  }
};

}  // namespace

std::unique_ptr<HeadEffect> make_elasticity_effect() { return std::make_unique<Elasticity>(); }

}  // namespace softdeca::fem
