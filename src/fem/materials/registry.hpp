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

}  // namespace softdeca::fem
