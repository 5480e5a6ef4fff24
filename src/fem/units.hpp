#pragma once
// Units of softdeca's FEM, stated once. Internally: millimetre (mm), newton (N), megapascal
// (MPa = N/mm^2), tonne/mm^3 for density, second (s). Then mass is in tonnes (t) and
// force = t * mm/s^2 = N, consistently. Input files use friendlier units and are converted on
// parse with the helpers below: Young's modulus E and tractions in kPa, density in kg/m^3,
// gravity in mm/s^2 (default 9810 mm/s^2 along -Y, glTF axes).
namespace softdeca::fem::units {

inline constexpr double kKpaToMpa = 1e-3;             ///< 1 kPa = 1e-3 N/mm^2
inline constexpr double kKgPerM3ToTonnePerMm3 = 1e-12; ///< 1 kg/m^3 = 1e-3 t / 1e9 mm^3
inline constexpr double kStandardGravity = 9810.0;    ///< mm/s^2

inline constexpr double mpa_from_kpa(double kpa) { return kpa * kKpaToMpa; }
inline constexpr double tonne_per_mm3_from_kg_per_m3(double rho) { return rho * kKgPerM3ToTonnePerMm3; }

}  // namespace softdeca::fem::units
