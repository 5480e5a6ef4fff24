#pragma once
// PETSc helpers shared by the FEM: the one checking macro (every PETSc call outside a PETSc
// callback goes through SOFTDECA_PETSC), owning handles for PETSc objects, lazy initialisation.
//
// Inside PETSc callbacks (SNES objective/function/Jacobian) nothing may throw: they open with
// PetscFunctionBeginUser, catch C++ exceptions and return a PETSc error code (see
// nonlinear_solver.cpp).
#include <petscis.h>
#include <petscksp.h>
#include <petscmat.h>
#include <petscsnes.h>
#include <petscsys.h>
#include <petscvec.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace softdeca::fem {

/// A PETSc call returned an error code. what(): the call, PETSc's text for the code and the
/// message of the error where it was first raised.
class PetscCallError : public std::runtime_error {
 public:
  PetscCallError(PetscErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  PetscErrorCode code() const { return code_; }

 private:
  PetscErrorCode code_;
};

/// "CALL failed (PETSc error N: TEXT: SPECIFIC)" from PetscErrorMessage for a failed call.
inline std::string petsc_error_text(PetscErrorCode code, const char* call) {
  const char* text = nullptr;
  char* specific = nullptr;
  PetscErrorMessage(static_cast<int>(code), &text, &specific);  // reads static strings only
  std::string m = std::string(call) + " failed (PETSc error " + std::to_string(static_cast<int>(code));
  if (text) m += std::string(": ") + text;
  if (specific && *specific) m += std::string(": ") + specific;
  return m + ")";
}

/// Evaluates a PETSc call once; throws PetscCallError naming it and PETSc's message on failure.
#define SOFTDECA_PETSC(call)                                                               \
  do {                                                                                     \
    const PetscErrorCode softdeca_petsc_ierr_ = (call);                                    \
    if (softdeca_petsc_ierr_ != 0)                                                         \
      throw ::softdeca::fem::PetscCallError(softdeca_petsc_ierr_,                          \
                                            ::softdeca::fem::petsc_error_text(softdeca_petsc_ierr_, #call)); \
  } while (0)

/// Move-only owner of a PETSc object: XDestroy on destruction (never after PetscFinalize), so a
/// throw between create and destroy leaks nothing. Pass to PETSc as the object itself (lvalues
/// only: `Vec v = a.create_vector();` does not compile, it would dangle), create into it with
/// SOFTDECA_PETSC(VecCreate...(..., h.out())).
template <typename T, PetscErrorCode (*Destroy)(T*)>
class PetscHandle {
 public:
  PetscHandle() = default;
  explicit PetscHandle(T object) : object_(object) {}
  ~PetscHandle() { reset(); }
  PetscHandle(PetscHandle&& o) noexcept : object_(o.release()) {}
  PetscHandle& operator=(PetscHandle&& o) noexcept {
    if (this != &o) {
      reset();
      object_ = o.release();
    }
    return *this;
  }
  PetscHandle(const PetscHandle&) = delete;
  PetscHandle& operator=(const PetscHandle&) = delete;

  T get() const { return object_; }
  operator T() const& { return object_; }  // NOLINT: PETSc objects are handles themselves
  operator T() const&& = delete;
  explicit operator bool() const { return object_ != nullptr; }
  /// Destroys the current object and returns the slot for a PETSc create call.
  T* out() {
    reset();
    return &object_;
  }
  T release() { return std::exchange(object_, nullptr); }
  /// Destroys the object now (its error code is dropped: nothing to do about it in a destructor).
  void reset() {
    if (object_ && !PetscFinalizeCalled) (void)Destroy(&object_);
    object_ = nullptr;
  }

 private:
  T object_ = nullptr;
};

using VecHandle = PetscHandle<Vec, VecDestroy>;
using MatHandle = PetscHandle<Mat, MatDestroy>;
using KSPHandle = PetscHandle<KSP, KSPDestroy>;
using SNESHandle = PetscHandle<SNES, SNESDestroy>;
using ISHandle = PetscHandle<IS, ISDestroy>;
using VecScatterHandle = PetscHandle<VecScatter, VecScatterDestroy>;
using MatNullSpaceHandle = PetscHandle<MatNullSpace, MatNullSpaceDestroy>;
using PetscRandomHandle = PetscHandle<PetscRandom, PetscRandomDestroy>;

/// Initialise PETSc (without command-line options) if nobody did yet. MPI must be initialised.
inline void ensure_petsc_initialized() {
  PetscBool initialized = PETSC_FALSE;
  SOFTDECA_PETSC(PetscInitialized(&initialized));
  if (!initialized) SOFTDECA_PETSC(PetscInitializeNoArguments());
}

}  // namespace softdeca::fem
