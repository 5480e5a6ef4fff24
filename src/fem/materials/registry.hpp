#pragma once
// The material registry: name -> factory. Each material file defines its factory; the list in
// registry.cpp names them (one line per material).
#include "fem/material.hpp"

namespace softdeca::fem {

/// Builds a material from the classic Lame parameters of (E, nu) and a density (tonne/mm^3).
/// A material may reparametrise (stable neo-Hookean does).
using MaterialFactory = MaterialPtr (*)(const Lame& classic, double density);

struct MaterialEntry {
  const char* name;
  MaterialFactory make;
};

const std::vector<MaterialEntry>& material_registry();

// Factories (one per file in src/fem/materials/).
MaterialPtr make_stable_neo_hookean(const Lame& classic, double density);
MaterialPtr make_neo_hookean(const Lame& classic, double density);

/// The opt-in inversion barrier of materials/inversion_barrier.cpp: below det F = threshold
/// (0: off) the energy gains -k mu (J - J0)^2 log(J / J0), continued below J0 / 100 by its
/// second-order Taylor polynomial (finite, also at J <= 0).
struct InversionBarrier {
  double threshold = 0.0;  ///< J0, -softdeca_inversion_barrier (0 <= J0 < 1)
  double stiffness = 100.0;  ///< k, -softdeca_inversion_barrier_stiffness (> 0), in units of mu
};
/// The barrier the PETSc options ask for (off when PETSc is not initialised). Throws InputError
/// (field = the option) for J0 outside [0, 1) or k <= 0.
InversionBarrier inversion_barrier_from_options();
/// `inner` with the barrier added (inner itself when b.threshold is 0).
MaterialPtr with_inversion_barrier(MaterialPtr inner, const InversionBarrier& b);
/// The material with_inversion_barrier wrapped (m itself when it has no barrier).
MaterialPtr without_inversion_barrier(const MaterialPtr& m);

}  // namespace softdeca::fem
