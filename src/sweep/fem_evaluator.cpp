// The production SampleEvaluator: the layered head model of each identity (lhm) and its FEM
// (fem::HeadSimulator on the rank group's communicator). Compiled only when the LHM and FEM
// implementations exist (SOFTDECA_HAVE_FEM, see CMakeLists.txt).
#include <map>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "lhm/pipeline.hpp"
#include "sweep/evaluator.hpp"

namespace softdeca::sweep {
namespace {

class FemEvaluator final : public SampleEvaluator {
 public:
  FemEvaluator(const SweepSpec& spec, MPI_Comm group) : spec_(spec), group_(group) {
    lhm::TemplateOptions options;
    options.level = spec.level;
    options.layers = spec.layers;
    // Deterministic: every rank builds the same template, so no broadcast is needed.
    template_ = lhm::build_template(options);
  }

  ResultsLayout layout() override {
    ResultsLayout l;
    l.num_vertices = template_.skin.num_vertices();
    l.faces = template_.skin.F;
    l.blendshape_names.assign(lhm::arkit_names().begin(), lhm::arkit_names().end());
    l.template_version = lhm::kTemplateVersion;
    l.evaluator = "fem";
    return l;
  }

  void prepare_identity(const IdentitySpec& id) override {
    sim_.reset();  // the simulator refers to model_
    switch (id.kind) {
      case IdentitySpec::Kind::kTemplate:
        model_ = template_;
        break;
      case IdentitySpec::Kind::kProcedural: {
        auto& coeffs = coefficients_[{id.seed, id.count}];
        if (coeffs.empty()) coeffs = lhm::sample_identities(id.seed, id.count);
        model_ = lhm::fit_model(template_, lhm::identity_skin(template_, coeffs.at(id.index)), id.name);
        break;
      }
      case IdentitySpec::Kind::kFile: {
        TriMesh skin = read_surface(id.file);
        if (skin.num_vertices() != template_.skin.num_vertices() || skin.F != template_.skin.F)
          throw InputError(id.file.string(), "skin", "not in template topology (expected " +
                                                         std::to_string(template_.skin.num_vertices()) + " vertices, same faces)");
        model_ = lhm::fit_model(template_, skin, id.name);
        break;
      }
    }
    sim_ = std::make_unique<fem::HeadSimulator>(model_, spec_.effects, group_);
  }

  fem::SampleResult evaluate(const Sample& sample, const fem::SolveControls& controls) override {
    if (!sim_) throw std::logic_error("evaluate() before prepare_identity()");
    return sim_->solve(sample.materials, sample.weights, controls);
  }

 private:
  const SweepSpec& spec_;
  MPI_Comm group_;
  lhm::HeadModel template_;
  lhm::HeadModel model_;
  std::unique_ptr<fem::HeadSimulator> sim_;
  std::map<std::pair<std::uint64_t, int>, std::vector<Eigen::VectorXd>> coefficients_;
};

}  // namespace

std::unique_ptr<SampleEvaluator> make_fem_evaluator(const SweepSpec& spec, MPI_Comm group) {
  return std::make_unique<FemEvaluator>(spec, group);
}

}  // namespace softdeca::sweep
