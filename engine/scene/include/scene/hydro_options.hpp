// qdstar engine: the one mapping from the scene's user-facing solver choice (scene::Solver) onto the
// hydro's own types (sph/options.hpp, sph/scheme.hpp). Each enum value is mapped by name, so that
// the two sides may be reordered independently.
#pragma once
#include <algorithm>

#include "scene/scene.hpp"
#include "sph/scheme.hpp"

namespace qdstar::scene {

/// The scheme and kernel family of a solver block (validate() has refused standard SPH with a
/// Gaussian kernel).
inline sph::Scheme hydro_scheme(const Solver& s) {
  switch (s.scheme) {
    case Scheme::kSPH: return sph::SphScheme{};
    case Scheme::kGSPH: break;
  }
  if (resolved_kernel(s.scheme, s.kernel) == Kernel::kWendlandC2) return sph::GsphWendlandC2{};
  return sph::GsphGaussian{};
}

inline sph::Interpolation hydro_interpolation(Interpolation i) {
  switch (i) {
    case Interpolation::kPoint: return sph::Interpolation::kPoint;
    case Interpolation::kCubic: return sph::Interpolation::kCubic;
    case Interpolation::kLinear: break;
  }
  return sph::Interpolation::kLinear;
}

inline sph::IdealSolver hydro_ideal_solver(RiemannSolver r) {
  switch (r) {
    case RiemannSolver::kVanLeer: return sph::IdealSolver::kVanLeer;
    case RiemannSolver::kAcoustic: return sph::IdealSolver::kAcoustic;
    case RiemannSolver::kExact: break;
  }
  return sph::IdealSolver::kExact;
}

inline sph::TillotsonSolver hydro_tillotson_solver(TillotsonRiemann t) {
  switch (t) {
    case TillotsonRiemann::kEffectiveGammaGeometric: return sph::TillotsonSolver::kEffectiveGammaGeometric;
    case TillotsonRiemann::kAcoustic: return sph::TillotsonSolver::kAcoustic;
    case TillotsonRiemann::kEffectiveGammaArithmetic: break;
  }
  return sph::TillotsonSolver::kEffectiveGammaArithmetic;
}

/// The hydro's physics options from the scene's solver block (the step control, cfl, force_factor,
/// eta, dt_min and threads, stays with the driver).
inline sph::HydroOptions hydro_options(const Solver& s) {
  sph::HydroOptions o;
  o.gsph.order = s.order;
  o.gsph.interpolation = hydro_interpolation(s.interpolation);
  o.gsph.solver.ideal = hydro_ideal_solver(s.riemann);
  o.gsph.solver.tillotson = hydro_tillotson_solver(s.tillotson);
  o.sph.alpha = s.av_alpha;
  o.sph.beta = s.av_beta;
  o.sph.alpha_min = std::min(s.av_alpha_min, s.av_alpha);  // the floor is capped at the ceiling
  o.sph.decay = s.av_decay;
  o.sph.alpha_u = s.conductivity_alpha;
  o.sph.symmetric_work = s.sph_symmetric_work;
  return o;
}

}  // namespace qdstar::scene
