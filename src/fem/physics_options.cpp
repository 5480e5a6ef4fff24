// The options that change a sample's physics (sample_api.hpp, physics_options): a registry.
#include <petscsys.h>

#include <cstdio>
#include <string>

#include "fem/petsc_util.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {
namespace {

/// How an option's value is read and normalised: a flag as 0/1, a number in %.15g (so "0.05"
/// and "5e-2" are one value), a string as given.
enum class Kind { kBool, kReal, kString };

/// One result-changing option: its name, kind and default (the normalised value that equals not
/// setting it).
struct PhysicsOption {
  const char* name;
  Kind kind;
  const char* default_value;
};

/// Options read by the effects that move a sample beyond the solver tolerance. Solver-path options
/// (-snes_*, -ksp_*, -pc_*, -softdeca_partial_relax*, -softdeca_partition, ...) are not here: they
/// change iterations and seconds, and the result only within the Newton tolerance.
constexpr PhysicsOption kPhysicsOptions[] = {
    {"-softdeca_target_blend", Kind::kString, "extension"},  // effects/muscles.cpp
    {"-softdeca_target_inside_skin", Kind::kBool, "0"},      // effects/muscles.cpp
    {"-softdeca_activation_skin_weight", Kind::kReal, "3"},  // activation.cpp (ActivationOptions)
    {"-softdeca_activation_jaw_skin_weight", Kind::kReal, "100"},  // activation.cpp
    {"-softdeca_inversion_barrier", Kind::kReal, "0"},             // materials/inversion_barrier.cpp
    {"-softdeca_inversion_barrier_stiffness", Kind::kReal, "100"},  // materials/inversion_barrier.cpp
};

}  // namespace

std::string physics_options() {
  std::string out;
  for (const PhysicsOption& o : kPhysicsOptions) {
    std::string value;
    PetscBool set = PETSC_FALSE;
    if (o.kind == Kind::kBool) {
      PetscBool b = PETSC_FALSE;
      SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, o.name, &b, &set));
      value = b ? "1" : "0";
    } else if (o.kind == Kind::kReal) {
      PetscReal r = 0;
      SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, o.name, &r, &set));
      char v[32];
      std::snprintf(v, sizeof v, "%.15g", static_cast<double>(r));
      value = v;
    } else {
      char v[256] = "";
      SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, o.name, v, sizeof v, &set));
      value = v;
    }
    if (!set || value == o.default_value) continue;
    if (!out.empty()) out += ' ';
    out += std::string(o.name) + ' ' + value;
  }
  return out;
}

std::string petsc_options_in_use() {
  char* all = nullptr;
  SOFTDECA_PETSC(PetscOptionsGetAll(nullptr, &all));
  std::string out = all ? all : "";
  SOFTDECA_PETSC(PetscFree(all));
  return out;
}

}  // namespace softdeca::fem
