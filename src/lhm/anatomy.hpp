#pragma once
// The procedural template anatomy as signed-distance-like fields (mm, glTF axes, negative
// inside). Internal to src/lhm: template_geometry.cpp meshes these fields; tests probe them.
//
// Construction (DESIGN §3): a "bony head" field g (smooth union of ellipsoids and capsules:
// neurocranium, brow ridge, maxilla, zygomatic bodies and arches, mandible hull, chin, nasal
// bones, neck) is the envelope of the skull. The skin is g offset outward by a smooth soft-tissue
// depth field t (Shepard interpolation of forensic landmark depths, Stephan & Simpson 2008,
// De Greef et al. 2006), plus soft features (nose, lips, ears), minus eye sockets and the mouth
// slit with its oral pocket. The skull parts are g carved by orbits, nasal aperture, the jaw gap
// and the teeth; the mandible is a shell of g inside the jaw region; g below the skull base and
// behind the jaw is the spine (the neck's support, its own part).
#include <Eigen/Core>
#include <vector>

namespace softdeca::lhm::anatomy {

using V3 = Eigen::Vector3d;

inline const V3 kEyeCentreL{32.0, 0.0, 72.0};  ///< left eyeball centre (mirror for right)
inline constexpr double kEyeRadius = 12.0;
inline constexpr double kMouthY = -62.0;      ///< stomion height
inline constexpr double kMouthHalfWidth = 24.0;
inline constexpr double kOcclusalY = -62.0;   ///< plane between upper and lower teeth
inline constexpr double kCondyleY = -18.0;    ///< top of the mandibular rami
inline constexpr double kToothRadius = 4.0;
inline constexpr double kUpperToothY = -57.2, kLowerToothY = -66.8;
/// Ramus axis of the mandible (left; a capsule of radius kRamusRadius in g): condyle to the
/// angle. Adult bigonial breadth 90-100 mm: the angle's outer surface at |x| ~ 48 mm (96 mm).
inline const V3 kCondyleL{52.0, -24.0, -3.0};
inline const V3 kGonionL{39.5, -86.0, -4.0};
inline constexpr double kRamusRadius = 5.0;
/// Skull base: bone below this height and behind kSpineFrontZ is the cervical column (part
/// spine), the rest the cranium; a 2 mm gap separates them.
inline constexpr double kSkullBaseY = -55.0;
inline constexpr double kSpineFrontZ = -8.0;

double bony_head(const V3& p);        ///< g
double depth_field(const V3& p);      ///< t (mm), the wanted skin-to-bone depth
double skin_base(const V3& p);        ///< skin without eye sockets and mouth
double skin(const V3& p);             ///< the skin field
double cranium(const V3& p);
double mandible(const V3& p);
double spine(const V3& p);            ///< the cervical column (fixed like the cranium)
double teeth(const V3& p, bool upper);  ///< capsule chain about the dental arch
double bone(const V3& p);             ///< min over all skull parts
/// Dental arch centreline (upper or lower), ordered from right (-X) to left (+X).
const std::vector<V3>& dental_arch(bool upper);
/// Unit gradient of `f` at p (central differences).
V3 gradient(double (*f)(const V3&), const V3& p, double h = 1e-3);

}  // namespace softdeca::lhm::anatomy
