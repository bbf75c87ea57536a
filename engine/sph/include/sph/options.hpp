// qdstar engine: the hydro's own option types. The scene's user-facing enums are mapped onto these
// once (scene/hydro_options.hpp); nothing in sph/ reads the scene.
#pragma once

namespace qdstar::sph {

/// V_ij^2 interpolation of the specific volume across a GSPH pair (docs/physics.md section 4.2, V^2 interpolation).
enum class Interpolation { kPoint, kLinear, kCubic };
/// Riemann solver of an ideal-gas pair (docs/physics.md section 7, Riemann solvers and the pair dispatch).
enum class IdealSolver { kExact, kVanLeer, kAcoustic };
/// How a pair with a Tillotson particle is turned into a Riemann problem (docs/physics.md section 7,
/// "Pair dispatch").
enum class TillotsonSolver { kEffectiveGammaArithmetic, kEffectiveGammaGeometric, kAcoustic };

}  // namespace qdstar::sph
