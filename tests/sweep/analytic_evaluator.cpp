#include "analytic_evaluator.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <thread>

#include "core/timer.hpp"
#include "lhm/icosphere.hpp"
#include "sweep/hash.hpp"

namespace softdeca::sweep::testing {
namespace {

int g_identity_builds = 0;

class AnalyticEvaluator final : public SampleEvaluator {
 public:
  AnalyticEvaluator(const SweepSpec& spec, MPI_Comm group, const AnalyticOptions& o)
      : group_(group), o_(o) {
    sphere_ = lhm::icosphere(spec.level);
    MPI_Comm_rank(group_, &rank_);
    MPI_Comm_size(group_, &size_);
  }

  ResultsLayout layout() override {
    ResultsLayout l;
    l.num_vertices = sphere_.num_vertices();
    l.faces = sphere_.F;
    for (int i = 0; i < 52; ++i) l.blendshape_names.push_back("shape" + std::to_string(i));
    l.template_version = 0;
    l.physics_version = o_.physics_version;
    l.physics_options = o_.physics_options;
    l.evaluator = "analytic-test";
    return l;
  }

  bool caches_identities() const override { return o_.cache_identities; }

  void prepare_identity(const IdentitySpec& id, const std::filesystem::path& cache_dir) override {
    if (o_.cache_identities && !cache_dir.empty() && rank_ == 0) {
      char name[64];
      std::snprintf(name, sizeof name, "analytic-%016llx", static_cast<unsigned long long>(id.key));
      const std::filesystem::path marker = cache_dir / name;
      if (!std::filesystem::exists(marker)) {
        ++g_identity_builds;
        std::filesystem::create_directories(cache_dir);
        const std::filesystem::path tmp = marker.string() + ".tmp" + std::to_string(::getpid());
        std::ofstream(tmp) << id.name << "\n";
        std::filesystem::rename(tmp, marker);
      }
    }
    Stream rng(id.key);
    const double ax = 70 + 10 * rng.uniform(), ay = 95 + 10 * rng.uniform(), az = 85 + 10 * rng.uniform();
    base_ = sphere_.V;
    base_.col(0) *= ax;
    base_.col(1) *= ay;
    base_.col(2) *= az;
  }

  /// Shape i's smooth offset field at x (the identity's "blendshape" i).
  static Eigen::RowVector3d offset(const Eigen::RowVector3d& x, int i) {
    const double phase = 0.37 * i;
    return {std::sin(x(1) / 20 + phase), std::cos(x(0) / 25 - phase), std::sin(x(2) / 30 + 2 * phase)};
  }
  RowMatX3d field(int i) const {
    RowMatX3d d(base_.rows(), 3);
    for (Eigen::Index v = 0; v < base_.rows(); ++v) d.row(v) = offset(base_.row(v), i);
    return d;
  }

  IdentityRig identity_rig() override {
    IdentityRig rig;
    rig.neutral = base_;
    rig.deltas.reserve(52);
    for (int i = 0; i < 52; ++i) rig.deltas.push_back(field(i));
    return rig;
  }

  fem::SampleResult evaluate(const Sample& s, const fem::SolveControls& c) override {
    Timer t;
    ++evaluations_;
    if (o_.stop_after >= 0 && evaluations_ > o_.stop_after) std::raise(SIGUSR1);
    if (o_.sleep_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(o_.sleep_ms));
    fem::SampleResult r;
    const bool needs_small_steps = o_.retry_every > 0 && s.row % o_.retry_every == 1;
    const bool never = o_.fail_every > 0 && s.row % o_.fail_every == 2;
    r.stats.converged = !never && !(needs_small_steps && c.initial_step > 1.0 / 16);
    r.stats.snes_reason = r.stats.converged ? "CONVERGED_FNORM_RELATIVE" : "DIVERGED_LINE_SEARCH";
    r.stats.load_steps = static_cast<int>(std::ceil(1.0 / c.initial_step));
    r.stats.newton_iterations = 3 * r.stats.load_steps;
    if (!r.stats.converged) {
      r.stats.seconds = t.seconds();
      return r;
    }
    const int V = static_cast<int>(base_.rows());
    const int first = static_cast<int>(static_cast<long long>(V) * rank_ / size_);
    const int last = static_cast<int>(static_cast<long long>(V) * (rank_ + 1) / size_);
    // Busy work whose amount depends on the sample (cheap and costly samples mix).
    const double scale = 0.5 + static_cast<double>(s.seed % 1024) / 1023.0;
    const long long iters = static_cast<long long>(o_.cost_ms * scale * 2e4 / std::max(1, V) * size_);
    RowMatX3d skin(V, 3), lin(V, 3);
    const double E = s.materials.fat.youngs_kpa, nu = s.materials.fat.poisson;
    const double k = s.materials.muscle_strength, Em = s.materials.muscle.youngs_kpa;
    for (int v = first; v < last; ++v) {
      const Eigen::RowVector3d x = base_.row(v);
      Eigen::RowVector3d d = Eigen::RowVector3d::Zero();
      for (int i = 0; i < 52; ++i)
        if (s.weights[i] != 0) d += s.weights[i] * offset(x, i);
      lin.row(v) = x + d;
      // "Physics": stiffer tissue moves less, strength scales the activation, nu swells.
      double g = k / (1 + 0.05 * E + 0.01 * Em);
      for (long long it = 0; it < iters; ++it) g = 0.5 * (g + k / (1 + 0.05 * E + 0.01 * Em) + 1e-12 * std::sin(g));
      skin.row(v) = x * (1 + 0.01 * (0.5 - nu)) + g * d;
    }
    if (size_ > 1) {  // gather the vertex blocks on every rank of the group
      std::vector<int> counts(size_), displs(size_);
      for (int r = 0; r < size_; ++r) {
        const int a = static_cast<int>(static_cast<long long>(V) * r / size_);
        const int b = static_cast<int>(static_cast<long long>(V) * (r + 1) / size_);
        counts[r] = 3 * (b - a);
        displs[r] = 3 * a;
      }
      MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DOUBLE, skin.data(), counts.data(), displs.data(), MPI_DOUBLE, group_);
      MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DOUBLE, lin.data(), counts.data(), displs.data(), MPI_DOUBLE, group_);
    }
    r.skin = std::move(skin);
    r.linear = std::move(lin);
    r.stats.residual_norm = 1e-9;
    r.stats.min_det_F = 1.0 / (1 + 0.1 * k);
    r.stats.valid = true;  // no tets here: converged and finite is valid
    r.stats.seconds = t.seconds();
    return r;
  }

 private:
  MPI_Comm group_;
  AnalyticOptions o_;
  TriMesh sphere_;
  RowMatX3d base_;
  int rank_ = 0, size_ = 1, evaluations_ = 0;
};

}  // namespace

int identity_builds() { return g_identity_builds; }

std::unique_ptr<SampleEvaluator> make_analytic_evaluator(const SweepSpec& spec, MPI_Comm group,
                                                         const AnalyticOptions& options) {
  return std::make_unique<AnalyticEvaluator>(spec, group, options);
}

}  // namespace softdeca::sweep::testing
