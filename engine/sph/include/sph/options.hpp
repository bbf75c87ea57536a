// qdstar engine: the hydro's own option types. The scene's user-facing enums are mapped onto these
// once (scene/hydro_options.hpp); nothing in sph/ reads the scene.
#pragma once

namespace qdstar::sph {

/// V_ij^2 interpolation of the specific volume across a GSPH pair (physics.md section 4.2).
enum class Interpolation { kPoint, kLinear, kCubic };
/// Riemann solver of an ideal-gas pair (physics.md section 7).
enum class IdealSolver { kExact, kVanLeer, kAcoustic };
/// How a pair with a Tillotson particle is turned into a Riemann problem (physics.md section 7).
enum class TillotsonSolver { kEffectiveGammaArithmetic, kEffectiveGammaGeometric, kAcoustic };

}  // namespace qdstar::sph
