// The options that change a sample's physics (sample_api.hpp, physics_options): a registry.
#include <petscsys.h>

#include <cstdio>
#include <stdexcept>
#include <string>

#include "fem/petsc_util.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {
namespace {

/// How an option's value is read and normalised: a flag as 0/1, a number in %.15g (so "0.05"
/// and "5e-2" are one value), a string as given.
enum class Kind { kBool, kReal, kString };

/// One result-changing option: its name, kind and default (the normalised value that equals not
/// setting it), and the option it only acts through (nullptr: none). An option whose `acts_with`
/// is at its default changes nothing, so it is left out: a barrier's stiffness without the barrier.
struct PhysicsOption {
  const char* name;
  Kind kind;
  const char* default_value;
  const char* acts_with = nullptr;
};

/// Options read by the effects that move a sample beyond the solver tolerance. Solver-path options
/// (-snes_*, -ksp_*, -pc_*, -softdeca_partial_relax*, -softdeca_partition, ...) are not here: they
/// change iterations and seconds, and the result only within the Newton tolerance.
constexpr PhysicsOption kPhysicsOptions[] = {
    {"-softdeca_target_blend", Kind::kString, "extension"},  // effects/muscles.cpp
    {"-softdeca_target_inside_skin", Kind::kBool, "0"},      // effects/muscles.cpp
    {"-softdeca_activation_skin_weight", Kind::kReal, "3"},  // activation.cpp (ActivationOptions)
    {"-softdeca_activation_jaw_skin_weight", Kind::kReal, "100"},  // activation.cpp
    {"-softdeca_lip_release", Kind::kReal, "18"},  // skull_constraints.cpp (an unset [skull] lip_release)
    {"-softdeca_inversion_barrier", Kind::kReal, "0"},             // materials/inversion_barrier.cpp
    {"-softdeca_inversion_barrier_stiffness", Kind::kReal, "100", "-softdeca_inversion_barrier"},
};

/// The option's value normalised by its kind; `set` says whether the database has it.
std::string normalised_value(const PhysicsOption& o, PetscBool* set) {
  if (o.kind == Kind::kBool) {
    PetscBool b = PETSC_FALSE;
    SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, o.name, &b, set));
    return b ? "1" : "0";
  }
  if (o.kind == Kind::kReal) {
    PetscReal r = 0;
    SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, o.name, &r, set));
    char v[32];
    std::snprintf(v, sizeof v, "%.15g", static_cast<double>(r));
    return v;
  }
  char v[256] = "";
  SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, o.name, v, sizeof v, set));
  return v;
}

/// Whether the option is set away from its default.
bool away_from_default(const PhysicsOption& o) {
  PetscBool set = PETSC_FALSE;
  const std::string value = normalised_value(o, &set);
  return set && value != o.default_value;
}

const PhysicsOption& physics_option(const char* name) {
  for (const PhysicsOption& o : kPhysicsOptions)
    if (std::string(o.name) == name) return o;
  throw std::logic_error(std::string("physics_options: ") + name + " is not in kPhysicsOptions");
}

}  // namespace

std::string physics_options() {
  std::string out;
  for (const PhysicsOption& o : kPhysicsOptions) {
    PetscBool set = PETSC_FALSE;
    const std::string value = normalised_value(o, &set);
    if (!set || value == o.default_value) continue;
    if (o.acts_with && !away_from_default(physics_option(o.acts_with))) continue;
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
