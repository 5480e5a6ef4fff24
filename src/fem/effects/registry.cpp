// The effect registry: one line per effect (application order), and the timer every effect is
// wrapped in (its build, and per solve its begin_sample plus every apply), reported under the
// effect's name in summary.json.
#include <algorithm>

#include "core/error.hpp"
#include "core/timer.hpp"
#include "fem/effects/effect.hpp"
#include "fem/jaw.hpp"

namespace softdeca::fem {

// Order matters where effects share model data: local-materials re-slots the materials that
// elasticity and muscles set up (so it follows them); the rest only add to what is there.
const std::vector<EffectEntry>& effect_registry() {
  static const std::vector<EffectEntry> entries = {
      {"elasticity", make_elasticity_effect, "passive hyperelastic fat and muscle layers (required)"},
      {"muscles", make_muscles_effect, "shape-targeting muscle activation from the 52 weights"},
      {"jaw", make_jaw_effect, "rigid mandible motion from jawOpen/jawLeft/jawRight/jawForward"},
      {"local-materials", make_local_materials_effect, "E and muscle-strength multipliers per face region / skin vertex"},
      {"weight-change", make_weight_change_effect, "fat rest-volume growth (0.7..1.5), global or per face region"},
      {"paralysis", make_paralysis_effect, "muscle activation scaled down by side and by muscle (needs muscles)"},
      {"gravity", make_gravity_effect, "body force of the change of gravity from upright 1 g"},
      {"inertia", make_inertia_effect, "mass and damping of a [sequence]'s time steps (euler, bdf2, newmark)"},
      {"contact", make_contact_effect, "IPC barrier and CCD step limit between the lips' skin (needs [head] mouth_cut)"},
  };
  return entries;
}

void validate_effect_names(const std::vector<std::string>& names, const std::string& source) {
  const auto& reg = effect_registry();
  std::string known;
  for (const auto& e : reg) known += (known.empty() ? "" : ", ") + std::string(e.name);
  for (const auto& n : names)
    if (std::none_of(reg.begin(), reg.end(), [&](const EffectEntry& e) { return n == e.name; }))
      throw InputError(source, "effects", "unknown effect '" + n + "' (known: " + known + ")");
  auto listed = [&](const char* n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  if (!listed("elasticity"))
    throw InputError(source, "effects", "'elasticity' must be listed (known: " + known + ")");
  if (listed("paralysis") && !listed("muscles"))
    throw InputError(source, "effects", "'paralysis' scales the activation of 'muscles': list 'muscles' too");
}

void check_jaw_weights(const std::vector<std::string>& effects, const std::array<double, 52>& weights,
                       const std::string& source, const std::string& field, const std::string& expression) {
  auto listed = [&](const char* n) { return std::find(effects.begin(), effects.end(), n) != effects.end(); };
  if (listed("muscles") && !listed("jaw") && has_jaw_motion(weights))
    throw InputError(source, field,
                     "'" + expression + "' moves the jaw, but effects list 'muscles' without 'jaw': the muscles would "
                     "target the jaw shapes' stretches while the mandible is held; list 'jaw' too or drop the jaw weights");
}

std::vector<std::string> default_effect_names() {
  // Every effect that changes nothing unless its settings ask for it; gravity with default
  // settings (the reference) adds a zero force, so the default list stays the historical one.
  return {"elasticity", "muscles", "jaw"};
}

namespace {

/// Times an effect's methods: build once, and per solve (begin_sample opens a frame) the
/// begin_sample and every apply of the continuation.
class TimedEffect : public HeadEffect {
 public:
  explicit TimedEffect(std::unique_ptr<HeadEffect> inner) : inner_(std::move(inner)) {}
  void build(HeadProblem& p) override {
    Timer t;
    inner_->build(p);
    build_seconds_ += t.seconds();
  }
  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    Timer t;
    frame_seconds_.push_back(0.0);
    inner_->begin_sample(p, s);
    frame_seconds_.back() += t.seconds();
  }
  void apply(double s, HeadProblem& p) override {
    Timer t;
    inner_->apply(s, p);
    if (frame_seconds_.empty()) frame_seconds_.push_back(0.0);
    frame_seconds_.back() += t.seconds();
  }
  void end_sample(HeadProblem& p, const Eigen::VectorXd& u, bool valid) override {
    Timer t;
    inner_->end_sample(p, u, valid);
    if (frame_seconds_.empty()) frame_seconds_.push_back(0.0);
    frame_seconds_.back() += t.seconds();
  }
  void finish_skin(const HeadProblem& p, const RowMatX3d& embedded, RowMatX3d& skin) override {
    Timer t;
    inner_->finish_skin(p, embedded, skin);
    if (frame_seconds_.empty()) frame_seconds_.push_back(0.0);
    frame_seconds_.back() += t.seconds();
  }
  void restart() override { inner_->restart(); }
  bool uses_rest_transform() const override { return inner_->uses_rest_transform(); }
  bool holds_lip_drum() const override { return inner_->holds_lip_drum(); }
  Json report() const override {
    Json j = inner_->report();
    double total = build_seconds_;
    for (double f : frame_seconds_) total += f;
    j["seconds"] = {{"build", build_seconds_}, {"frames", frame_seconds_}, {"total", total}};
    return j;
  }

 private:
  std::unique_ptr<HeadEffect> inner_;
  double build_seconds_ = 0.0;
  std::vector<double> frame_seconds_;
};

}  // namespace

std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> make_effects(
    const std::vector<std::string>& names, const std::string& source) {
  validate_effect_names(names, source);
  std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> out;
  for (const auto& e : effect_registry())
    if (std::find(names.begin(), names.end(), e.name) != names.end())
      out.emplace_back(e.name, std::make_unique<TimedEffect>(e.make()));
  return out;
}

}  // namespace softdeca::fem
