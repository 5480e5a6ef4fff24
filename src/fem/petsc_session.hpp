#pragma once
// RAII PETSc initialisation for programs that already called MPI_Init (softdeca's main, tests).
#include <string>
#include <vector>

namespace softdeca::fem {

/// PetscInitialize with `options` as if they were the command line (e.g. {"-snes_monitor",
/// "-ksp_type", "cg", "-options_file", "F"}); PetscFinalize in the destructor. Does nothing if
/// PETSc is already initialised (then the destructor does not finalise either). MPI must be
/// initialised by the caller (PETSc then leaves MPI_Finalize to it).
class PetscSession {
 public:
  explicit PetscSession(const std::vector<std::string>& options = {});
  ~PetscSession();
  PetscSession(const PetscSession&) = delete;
  PetscSession& operator=(const PetscSession&) = delete;

 private:
  bool owns_ = false;
};

/// Sets option `name` (e.g. "-pc_type") to `value` in the global options database unless the user
/// already set it: project defaults that any command-line option overrides.
void set_default_option(const std::string& name, const std::string& value);

}  // namespace softdeca::fem
