// The production SampleEvaluator: the layered head model of each identity (lhm) and its FEM
// (fem::HeadSimulator on the rank group's communicator).
//
// Identity cache: an identity's head model (template, the template fitted to its skin, or a model
// folder's model as it is) and its activation data (the 52 volumetric extensions' log-stretches)
// cost seconds to minutes to build and are the same for every sample of that identity. With a cache folder, each identity is built
// once, into `CACHE/identity-<key>-L<level>-K<layers>-v<template version>-t<template key>/` (model.h5 and
// activation.h5, each written to a temporary name and renamed), and every rank group loads it from
// there. The model is always loaded from the file, also by the group that just built it, so a
// sample's result cannot depend on which group built its identity. With [resolution] mouth_cut
// the entry's model.h5 stays closed: the cut is applied after loading (lhm::apply_model_options)
// and its activation is activation-mouth-cut.h5. The template every fit starts from is cached
// the same way, in `CACHE/template-L<level>-K<layers>-v<template version>-t<template key>/`, and loaded
// from there by every rank (built only when the entry is missing and only when needed), so a
// restarted or repeated sweep with every identity cached builds no template. The template key
// (lhm/template_key.hpp: a hash of src/lhm's sources, the resolution and the format version) is
// in both names and stored on each entry's model.h5: an entry of another template generator is
// never found, and one whose stored key differs from its name is refused (InputError) on load.
#include <unistd.h>

#include <cstdio>
#include <map>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "fem/activation.hpp"
#include "fem/petsc_util.hpp"
#include "fem/template_cache.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/template_key.hpp"
#include "sweep/evaluator.hpp"

namespace fs = std::filesystem;

namespace softdeca::sweep {
namespace {

/// The template the spec's resolution builds (and every fit starts from).
lhm::TemplateOptions template_options(const SweepSpec& spec) {
  lhm::TemplateOptions options;
  options.level = spec.level;
  options.layers = spec.layers;
  return options;
}

/// Folder name of an identity's cache entry: the identity's key and everything else its model
/// depends on (resolution, template generator version and key).
std::string cache_entry_name(const IdentitySpec& id, const lhm::TemplateOptions& options) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "identity-%016llx-L%d-K%d-v%d-t%s", static_cast<unsigned long long>(id.key),
                options.level, options.layers, lhm::kTemplateVersion, lhm::template_key(options).c_str());
  return buf;
}

/// The template's cache entry name (its key as in cache_entry_name).
std::string template_entry_name(const lhm::TemplateOptions& options) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "template-L%d-K%d-v%d-t%s", options.level, options.layers, lhm::kTemplateVersion,
                lhm::template_key(options).c_str());
  return buf;
}

/// The model of cache entry `dir`, which must carry `key`: InputError naming the file and the
/// attribute otherwise (an entry renamed or written by hand; never used).
lhm::HeadModel load_cache_entry(const fs::path& dir, const std::string& key) {
  std::string why;
  auto m = lhm::load_keyed_model(dir, key, &why);
  if (!m)
    throw InputError((dir / "model.h5").string(), "template_key",
                     why + ": refusing this cache entry (delete it and the sweep rebuilds it)");
  return std::move(*m);
}

/// Saves `model` as DIR/model.h5 with the template key `key`, atomically: into a private
/// temporary folder, renamed to DIR. A concurrent writer that got there first wins (its folder
/// holds the same model).
void save_model_entry(const lhm::HeadModel& model, const fs::path& dir, const std::string& key) {
  const fs::path tmp = dir.string() + ".tmp-" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  lhm::save_model(model, tmp);
  lhm::store_template_key(tmp, key);
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) {
    fs::remove_all(tmp);
    if (!fs::exists(dir / "model.h5")) throw std::runtime_error("cannot create identity cache " + dir.string() + ": " + ec.message());
  }
}

class FemEvaluator final : public SampleEvaluator {
 public:
  FemEvaluator(const SweepSpec& spec, MPI_Comm group) : spec_(spec), group_(group) {
    MPI_Comm_rank(group_, &group_rank_);
    // PetscInitialize is collective over COMM_WORLD: do it here, where every rank of the run
    // constructs its evaluator at once, not lazily in the first HeadSimulator (groups build
    // those at different times and would deadlock).
    fem::ensure_petsc_initialized();
  }

  void use_cache_dir(const fs::path& cache_dir) override { cache_dir_ = cache_dir; }

  ResultsLayout layout() override {
    ResultsLayout l;
    const TriMesh skin = uses_model_folders(spec_) ? common_model_skin() : template_model().skin;
    l.num_vertices = skin.num_vertices();
    l.faces = skin.F;
    l.blendshape_names.assign(lhm::arkit_names().begin(), lhm::arkit_names().end());
    l.template_version = lhm::kTemplateVersion;
    l.physics_version = fem::kPhysicsVersion;
    l.physics_options = fem::physics_options();
    l.petsc_options = fem::petsc_options_in_use();
    l.evaluator = "fem";
    l.identity_code_names = lhm::identity_mode_names();
    return l;
  }

  bool caches_identities() const override { return true; }

  void prepare_identity(const IdentitySpec& id, const fs::path& cache_dir) override {
    sim_.reset();  // the simulator refers to model_
    code_ = identity_code(id);
    lhm::ModelOptions options;
    options.mouth_cut = spec_.mouth_cut;
    if (cache_dir.empty()) {
      model_ = build_model(id);
      lhm::apply_model_options(model_, options);
      fem::set_activation_cache_file({});
    } else {
      const lhm::TemplateOptions topt = template_options(spec_);
      const fs::path entry = cache_dir / cache_entry_name(id, topt);
      ensure_cache_entry(entry, "identity", [&] { return build_model(id); });
      // The entry holds the closed model; the cut is applied on load (deterministic), its
      // activation has its own file.
      model_ = load_cache_entry(entry, lhm::template_key(topt));
      lhm::apply_model_options(model_, options);
      fem::set_activation_cache_file(entry / fem::activation_file_name(options));
    }
    sim_ = std::make_unique<fem::HeadSimulator>(model_, spec_.effects, group_);
  }

  IdentityRig identity_rig() override {
    if (!sim_) throw std::logic_error("identity_rig() before prepare_identity()");
    IdentityRig rig;
    rig.neutral = model_.skin.V;
    rig.deltas = model_.blendshapes.deltas;
    rig.code = code_;
    return rig;
  }

  fem::SampleResult evaluate(const Sample& sample, const fem::SolveControls& controls) override {
    if (!sim_) throw std::logic_error("evaluate() before prepare_identity()");
    return sim_->solve(sample.materials, sample.weights, controls);
  }

  // A sequence as `softdeca simulate` runs one: a fresh start (no history), then each frame from
  // the last valid one, with "inertia" a time step of the integrator.
  std::vector<fem::SampleResult> evaluate_sequence(const std::vector<const Sample*>& frames,
                                                   const fem::SolveControls& controls) override {
    if (!sim_) throw std::logic_error("evaluate_sequence() before prepare_identity()");
    sim_->restart_sequence();
    std::vector<fem::SampleResult> out;
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const std::array<double, 52>* previous = f > 0 ? &frames[f - 1]->weights : nullptr;
      out.push_back(sim_->solve_frame(frames[f]->materials, frames[f]->weights, previous, controls));
      if (!out.back().stats.converged) break;  // collective: the same on every rank of the group
    }
    return out;
  }

 private:
  /// Identity-space coefficients of `id` (procedural identities; the template is all zeros;
  /// a file identity has none).
  Eigen::VectorXd identity_code(const IdentitySpec& id) {
    const Eigen::Index C = static_cast<Eigen::Index>(lhm::identity_mode_names().size());
    switch (id.kind) {
      case IdentitySpec::Kind::kTemplate:
        return Eigen::VectorXd::Zero(C);
      case IdentitySpec::Kind::kProcedural: {
        auto& coeffs = coefficients_[{id.seed, id.count}];
        if (coeffs.empty()) coeffs = lhm::sample_identities(id.seed, id.count);
        return coeffs.at(id.index);
      }
      case IdentitySpec::Kind::kFile:
      case IdentitySpec::Kind::kModel:
        return {};
    }
    return {};
  }

  static bool uses_model_folders(const SweepSpec& spec) {
    return !spec.identities.empty() && spec.identities.front().kind == IdentitySpec::Kind::kModel;
  }

  /// The skin of the spec's model folders, which must all have the same topology (one results
  /// file, one skin topology).
  TriMesh common_model_skin() const {
    TriMesh first;
    for (const auto& id : spec_.identities) {
      const lhm::HeadModel m = lhm::load_model(id.file);
      if (first.num_vertices() == 0) {
        first = m.skin;
      } else if (m.skin.num_vertices() != first.num_vertices() || m.skin.F != first.F) {
        throw InputError(id.file.string(), "skin", "topology differs from " + spec_.identities.front().file.string() +
                                                       " (expected " + std::to_string(first.num_vertices()) +
                                                       " vertices and the same faces: one results file holds one topology)");
      }
    }
    return first;
  }

  /// Writes the cache entry `entry` (model.h5, save_model_entry) with `build`'s model unless the
  /// group's rank 0 finds it there: every rank of the group builds (deterministic), the group's
  /// rank 0 writes, and a failed write throws on every rank. Collective over the group.
  template <class Build>
  void ensure_cache_entry(const fs::path& entry, const char* what, Build&& build) {
    int fresh = fs::exists(entry / "model.h5");
    MPI_Bcast(&fresh, 1, MPI_INT, 0, group_);
    if (fresh) return;
    const lhm::HeadModel built = build();
    int ok = 1;
    std::string error;
    if (group_rank_ == 0) {
      try {
        fs::create_directories(entry.parent_path());
        save_model_entry(built, entry, lhm::template_key(template_options(spec_)));
      } catch (const std::exception& e) {
        ok = 0;
        error = e.what();
      }
    }
    MPI_Bcast(&ok, 1, MPI_INT, 0, group_);
    if (!ok) throw std::runtime_error(error.empty() ? std::string(what) + " cache not written (see the group's rank 0)" : error);
  }

  /// The template at the spec's resolution, built once per evaluator (identities.models: never
  /// asked for). With a cache folder it is the entry's model.h5 (written first when missing: every
  /// rank of the group builds it, deterministically; the group's rank 0 writes), loaded also by the
  /// group that built it, so a fit never depends on whether the template came from the cache.
  const lhm::HeadModel& template_model() {
    if (template_ready_) return template_;
    const lhm::TemplateOptions options = template_options(spec_);
    if (cache_dir_.empty()) {
      template_ = lhm::build_template(options);
    } else {
      const fs::path entry = cache_dir_ / template_entry_name(options);
      ensure_cache_entry(entry, "template", [&] { return lhm::build_template(options); });
      template_ = load_cache_entry(entry, lhm::template_key(options));
      log::info("template: loaded %s", entry.c_str());
    }
    template_ready_ = true;
    return template_;
  }

  /// The head model of `id`: the template, or the template fitted to the identity's skin.
  lhm::HeadModel build_model(const IdentitySpec& id) {
    if (id.kind == IdentitySpec::Kind::kModel) return lhm::load_model(id.file);  // no template needed
    const lhm::HeadModel& tmpl = template_model();
    switch (id.kind) {
      case IdentitySpec::Kind::kTemplate:
        return tmpl;
      case IdentitySpec::Kind::kProcedural:
        return lhm::fit_model(tmpl, lhm::identity_skin(tmpl, identity_code(id)), id.name);
      case IdentitySpec::Kind::kFile: {
        TriMesh skin = read_surface(id.file);
        if (skin.num_vertices() != tmpl.skin.num_vertices() || skin.F != tmpl.skin.F)
          throw InputError(id.file.string(), "skin", "not in template topology (expected " +
                                                         std::to_string(tmpl.skin.num_vertices()) + " vertices, same faces)");
        return lhm::fit_model(tmpl, skin, id.name);
      }
      case IdentitySpec::Kind::kModel:
        return lhm::load_model(id.file);
    }
    throw std::logic_error("unknown identity kind");
  }

  const SweepSpec& spec_;
  MPI_Comm group_;
  int group_rank_ = 0;
  fs::path cache_dir_;             ///< the run's identity cache (empty: none)
  lhm::HeadModel template_;        ///< valid once template_ready_ (template_model())
  bool template_ready_ = false;
  lhm::HeadModel model_;
  Eigen::VectorXd code_;
  std::unique_ptr<fem::HeadSimulator> sim_;
  std::map<std::pair<std::uint64_t, int>, std::vector<Eigen::VectorXd>> coefficients_;
};

}  // namespace

std::unique_ptr<SampleEvaluator> make_fem_evaluator(const SweepSpec& spec, MPI_Comm group) {
  return std::make_unique<FemEvaluator>(spec, group);
}

}  // namespace softdeca::sweep
