// qdstar engine: Rankine-Hugoniot shocked state for any EOS of the module (see hugoniot.hpp).
#include "eos/hugoniot.hpp"

#include <cmath>

#include "core/error.hpp"

namespace qdstar::eos {
namespace {

/// Compression is parametrised by s = rho1/rho0 - 1 > 0 (dimensionless), which keeps weak shocks
/// (s ~ u_p/c0) well resolved. Search range for s:
constexpr double kSMin = 1e-14;  ///< below this, 1 + s loses the digits the jump needs
constexpr double kSMax = 1e4;    ///< 1e4-fold compression: beyond any EOS of interest
constexpr double kSStart = 1e-3;
constexpr int kMaxIter = 200;
constexpr double kRelTolP = 1e-13;   ///< |P_eos - P1| <= kRelTolP (P1 - P0) ends the iteration
constexpr double kRelTolS = 4e-16;   ///< so does a bracket narrower than kRelTolS * s

/// The jump conditions at a trial compression s, all explicit in s.
struct Trial {
  double s = 0;
  double rho1 = 0;    ///< kg/m^3
  double us = 0;      ///< shock speed, m/s (mass)
  double jump = 0;    ///< P1 - P0 = rho0 Us up (momentum), Pa
  double p1 = 0;      ///< P1 from momentum, Pa
  double u1 = 0;      ///< J/kg (energy)
  double p_eos = 0;   ///< evaluate(mat, rho1, u1).p, Pa
  double f = 0;       ///< residual p_eos - p1, Pa: < 0 below the root, > 0 above
};

struct Problem {
  const Material& mat;
  double rho0, u0, p0, up;

  Trial at(double s) const {
    Trial t;
    t.s = s;
    t.rho1 = rho0 * (1.0 + s);
    t.us = up * (1.0 + s) / s;                    // mass: rho0 Us = rho1 (Us - up)
    t.jump = rho0 * t.us * up;                    // momentum
    t.p1 = p0 + t.jump;
    const double dv = s / (rho0 * (1.0 + s));     // 1/rho0 - 1/rho1, m^3/kg
    // energy: u1 - u0 = (P1 + P0)/2 dv, written as up^2/2 + P0 dv (identical by mass and momentum,
    // and free of the cancellation of the large P1 dv at weak shocks)
    t.u1 = u0 + 0.5 * up * up + p0 * dv;
    t.p_eos = evaluate(mat, t.rho1, t.u1).p;
    t.f = t.p_eos - t.p1;
    return t;
  }
};

HugoniotState to_state(const Trial& t, double up) {
  return HugoniotState{t.rho1, t.u1, t.p_eos, t.us, up};
}

/// Relative to the pressure jump, not to P1, so that weak shocks (jump << P0) are resolved too.
bool converged(const Trial& t) { return std::fabs(t.f) <= kRelTolP * t.jump; }

}  // namespace

HugoniotState tillotson_hugoniot(const Material& mat, double rho0, double u0, double particle_speed) {
  if (!std::isfinite(rho0) || !(rho0 > 0.0)) throw InvalidInput("hugoniot.rho0", "must be finite and > 0");
  if (!std::isfinite(u0) || u0 < 0.0) throw InvalidInput("hugoniot.u0", "must be finite and >= 0");
  if (!std::isfinite(particle_speed) || !(particle_speed > 0.0)) {
    throw InvalidInput("hugoniot.particle_speed", "must be finite and > 0");
  }
  const Problem pb{mat, rho0, u0, evaluate(mat, rho0, u0).p, particle_speed};

  // 1. Bracket the first sign change of f, scanning s by factors of 2 from kSStart.
  Trial lo = pb.at(kSStart);
  Trial hi = lo;
  if (lo.f < 0.0) {
    do {
      lo = hi;
      if (hi.s * 2.0 > kSMax) throw NumericalFailure("tillotson_hugoniot: no root below 1e4-fold compression");
      hi = pb.at(hi.s * 2.0);
    } while (hi.f < 0.0);
  } else {
    do {
      hi = lo;
      if (lo.s * 0.5 < kSMin) throw NumericalFailure("tillotson_hugoniot: shock too weak to resolve");
      lo = pb.at(lo.s * 0.5);
    } while (lo.f >= 0.0);
  }
  if (converged(hi)) return to_state(hi, particle_speed);

  // 2. False position with the Illinois modification; bisection when the bracket fails to halve
  //    twice in a row. Invariant: lo.f < 0 <= hi.f.
  double flo = lo.f, fhi = hi.f;  // possibly down-weighted copies (Illinois)
  int side = 0, stall = 0;
  Trial best = std::fabs(lo.f) < std::fabs(hi.f) ? lo : hi;
  for (int it = 0; it < kMaxIter; ++it) {
    const double width = hi.s - lo.s;
    double s = (lo.s * fhi - hi.s * flo) / (fhi - flo);
    if (stall >= 2 || !(s > lo.s && s < hi.s)) {
      s = 0.5 * (lo.s + hi.s);
      stall = 0;
    }
    const Trial t = pb.at(s);
    if (std::fabs(t.f) < std::fabs(best.f)) best = t;
    if (converged(t)) return to_state(t, particle_speed);
    if (t.f < 0.0) {
      lo = t;
      flo = t.f;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = t;
      fhi = t.f;
      if (side == +1) flo *= 0.5;
      side = +1;
    }
    stall = (hi.s - lo.s) > 0.5 * width ? stall + 1 : 0;
    if (hi.s - lo.s <= kRelTolS * hi.s) break;  // bracket at round-off: the best point is the root
  }
  return to_state(best, particle_speed);
}

}  // namespace qdstar::eos
