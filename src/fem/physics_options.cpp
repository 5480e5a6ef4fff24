// The options that change a sample's physics (sample_api.hpp, physics_options): a registry.
#include <petscsys.h>

#include <string>

#include "fem/petsc_util.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {
namespace {

/// One result-changing option: its name, whether it is a flag (PetscOptionsGetBool) or a string,
/// and its default (the value that equals not setting it).
struct PhysicsOption {
  const char* name;
  bool is_bool;
  const char* default_value;
};

/// Options read by the effects that move a sample beyond the solver tolerance. Solver-path options
/// (-snes_*, -ksp_*, -pc_*, -softdeca_partial_relax*, -softdeca_partition, ...) are not here: they
/// change iterations and seconds, and the result only within the Newton tolerance.
constexpr PhysicsOption kPhysicsOptions[] = {
    {"-softdeca_target_blend", false, "extension"},  // effects/muscles.cpp
    {"-softdeca_target_inside_skin", true, "0"},     // effects/muscles.cpp
};

}  // namespace

std::string physics_options() {
  std::string out;
  for (const PhysicsOption& o : kPhysicsOptions) {
    std::string value;
    PetscBool set = PETSC_FALSE;
    if (o.is_bool) {
      PetscBool b = PETSC_FALSE;
      SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, o.name, &b, &set));
      value = b ? "1" : "0";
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
