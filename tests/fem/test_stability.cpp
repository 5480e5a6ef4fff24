// Hard cases stay numerically stable (label stability; docs/stability.md): the quick set of
// fem/stability.hpp on the template at level 3, one layer per tissue (the smallest template
// with tets under the whole face), default material. Each case: converged with min det F > 0,
// finite values and an energy below the rest state's, or a recorded graceful failure (status
// and reason). The template is built once, one solver per distinct effect list of the cases
// (StabilitySolvers), the activation data once (a cache file in the test's folder).
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <filesystem>

#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/stability.hpp"
#include "lhm/pipeline.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

class Stability : public ::testing::TestWithParam<StabilityCase> {
 protected:
  static void SetUpTestSuite() {
    petsc_ = new PetscSession();
    model_ = &fixtures::template_model(3, 1);
    set_activation_cache_file(std::filesystem::current_path() / "stability_activation.h5");
    solvers_ = new StabilitySolvers(*model_, MPI_COMM_SELF);
  }
  static void TearDownTestSuite() {
    delete solvers_;
    delete petsc_;
  }
  static PetscSession* petsc_;
  static const lhm::HeadModel* model_;
  static StabilitySolvers* solvers_;
};
PetscSession* Stability::petsc_ = nullptr;
const lhm::HeadModel* Stability::model_ = nullptr;
StabilitySolvers* Stability::solvers_ = nullptr;

}  // namespace

TEST_P(Stability, ConvergesValidOrFailsGracefully) {
  const StabilityOutcome o = run_stability_case(solvers_->for_case(GetParam()), GetParam());
  std::printf("%-22s %-7s %3d Newton, %d load steps, %d cutbacks, min det F %.3g, %lld inverted, E %.4g -> %.4g, %.1f s %s\n",
              o.name.c_str(), o.status.c_str(), o.newton_iterations, o.load_steps, o.cutbacks, o.min_det_F,
              o.inverted_tets, o.energy_rest, o.energy_solution, o.seconds, o.reason.c_str());
  std::string why;
  EXPECT_TRUE(stability_ok(o, &why)) << why;
  EXPECT_FALSE(o.status.empty());
  if (o.converged) {
    EXPECT_TRUE(o.valid) << o.reason;
    EXPECT_GT(o.min_det_F, 0.0);
    EXPECT_EQ(o.inverted_tets, 0);
    EXPECT_TRUE(o.finite);
    EXPECT_LE(o.energy_solution, o.energy_rest);
    EXPECT_LT(o.energy_solution, o.energy_rest);  // every case loads the head: the rest state is not a minimum
  } else {
    EXPECT_FALSE(o.valid);
    EXPECT_EQ(o.status, "failed");
    EXPECT_FALSE(o.reason.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Quick, Stability, ::testing::ValuesIn(quick_stability_cases()),
                         [](const ::testing::TestParamInfo<StabilityCase>& i) {
                           std::string n = i.param.name;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });
