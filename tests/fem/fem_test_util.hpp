#pragma once
// Shared helpers of the FEM tests: a PETSc session for the whole test program, model builders.
#include <gtest/gtest.h>

#include <memory>

#include "fem/fem_mesh.hpp"
#include "fem/material.hpp"
#include "fem/model.hpp"
#include "fem/petsc_session.hpp"

namespace softdeca::fem::test {

/// PETSc initialised before the tests, finalised after them (before MPI_Finalize).
class PetscEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { session_ = std::make_unique<PetscSession>(); }
  void TearDown() override { session_.reset(); }

 private:
  std::unique_ptr<PetscSession> session_;
};

inline MaterialPtr material(const std::string& name, double E_kpa = 1000.0, double nu = 0.3,
                            double density = 1000.0) {
  MaterialParams p;
  p.model = name;
  p.youngs_kpa = E_kpa;
  p.poisson = nu;
  p.density = density;
  return make_material(p, "test");
}

/// A model over `fm` with one material, no loads.
inline ElasticModel model_of(const FemMesh& fm, const MaterialPtr& mat) {
  ElasticModel m;
  m.mesh = fm.mesh;
  m.materials = {mat};
  m.tet_material.assign(fm.mesh.num_tets(), 0);
  m.prescribed_u = Eigen::VectorXd::Zero(m.num_dofs());
  return m;
}

/// Constrains component `c` (or all if c < 0) of the nodes of set `name`.
inline void constrain(ElasticModel& m, const FemMesh& fm, const std::string& name, int c) {
  DirichletSet s{name, {}};
  for (int n : fm.sets.at(name).nodes)
    for (int k = 0; k < 3; ++k)
      if (c < 0 || c == k) s.dofs.push_back(3 * n + k);
  m.dirichlet.push_back(s);
}

}  // namespace softdeca::fem::test
