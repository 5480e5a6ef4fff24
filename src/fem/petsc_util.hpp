#pragma once
// PETSc helpers shared by the FEM: error checks that throw, and lazy initialisation.
#include <petscsys.h>

#include <stdexcept>
#include <string>

namespace softdeca::fem {

/// Throws std::runtime_error naming the call when a PETSc call fails.
inline void petsc_check(PetscErrorCode code, const char* call) {
  if (code != 0) throw std::runtime_error(std::string("PETSc call failed (code ") +
                                          std::to_string(static_cast<int>(code)) + "): " + call);
}
#define SOFTDECA_PETSC(call) ::softdeca::fem::petsc_check((call), #call)

/// Initialise PETSc (without command-line options) if nobody did yet. MPI must be initialised.
inline void ensure_petsc_initialized() {
  PetscBool initialized = PETSC_FALSE;
  PetscInitialized(&initialized);
  if (!initialized) SOFTDECA_PETSC(PetscInitializeNoArguments());
}

}  // namespace softdeca::fem
