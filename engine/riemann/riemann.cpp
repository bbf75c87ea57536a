// qdstar engine: one-dimensional Riemann solvers (docs/physics.md section 7, Riemann solvers).
//  - exact_ideal: Toro (2009), "Riemann Solvers and Numerical Methods for Fluid Dynamics", 3rd ed.,
//    ch. 4: Newton on f_L(p) + f_R(p) + (u_R - u_L) = 0 (eqs. 4.5-4.9, 4.37), started from the
//    PVRS/TRRS/TSRS guesses of sec. 4.3.2 chosen adaptively as in sec. 9.5 (PVRS window widened),
//    vacuum generation and vacuum states as in sec. 4.6.
//  - van_leer: van Leer (1979), J. Comput. Phys. 32, 101 (the GSPH classic, Inutsuka 2002):
//    Newton-like iteration on u*_L(p) = u*_R(p) with Lagrangian wave speeds W_K and slopes Z_K.
//  - acoustic: linearised Lagrangian solver with impedances Z = rho c (any EOS, p may be < 0).
//  - ExactSolution: sampling of the self-similar solution (Toro sec. 4.5, vacuum sec. 4.6).
// Hot-loop rules: no allocation, no exceptions, at most one pow per rarefaction side per iteration.
#include "riemann/riemann.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qdstar::riemann {
namespace {

/// gamma-dependent constants (Toro's G1..G8, named); three independent divisions.
struct Gas {
  double g;     ///< gamma
  double z;     ///< (g-1)/(2g), the rarefaction exponent
  double g4;    ///< 2/(g-1)
  double g5;    ///< 2/(g+1)
  double g6;    ///< (g-1)/(g+1)
  explicit Gas(double gamma) : g(gamma) {
    const double igm1 = 1.0 / (gamma - 1.0), igp1 = 1.0 / (gamma + 1.0), ig = 1.0 / gamma;
    z = 0.5 * (gamma - 1.0) * ig;
    g4 = 2.0 * igm1;
    g5 = 2.0 * igp1;
    g6 = (gamma - 1.0) * igp1;
  }
};

/// One side with the quantities the pressure function needs; p >= 0, rho > 0.
struct Side {
  double rho, u, p, c;
  double A;      ///< 2/((g+1) rho)
  double B;      ///< (g-1)/(g+1) p
  double rc;     ///< rho c
  double inv_p;  ///< 1/p (0 for a cold side, whose rarefaction branch is never taken)
  double g4c;    ///< 2 c/(g-1)
};

inline Side make_side(const State& s, const Gas& gas) {
  Side k{};
  const double inv_rho = 1.0 / s.rho;
  k.rho = s.rho;
  k.u = s.u;
  k.p = std::max(s.p, 0.0);
  k.c = std::sqrt(gas.g * k.p * inv_rho);
  k.A = gas.g5 * inv_rho;
  k.B = gas.g6 * k.p;
  k.rc = k.rho * k.c;
  k.inv_p = k.p > 0 ? 1.0 / k.p : 0.0;
  k.g4c = gas.g4 * k.c;
  return k;
}

/// Toro eqs. (4.6)-(4.7) and their derivative (4.37). Shock branch for p >= p_K (no pow, and safe
/// for a cold side p_K = 0); rarefaction branch with one pow. Requires p > 0.
inline void pressure_function(double p, const Side& k, const Gas& gas, double& f, double& df) {
  if (p >= k.p) {
    const double inv = 1.0 / (p + k.B);
    const double q = std::sqrt(k.A * inv);
    f = (p - k.p) * q;
    df = q * (1.0 - 0.5 * (p - k.p) * inv);
  } else {
    const double x = p * k.inv_p;
    const double xz = std::pow(x, gas.z);
    f = k.g4c * (xz - 1.0);
    df = xz / (x * k.rc);  // (1/(rho c)) x^(-(g+1)/(2g)) = x^z / (x rho c)
  }
}

/// Toro sec. 4.6: p* = 0 with at least one vacuum state (rho <= 0).
Star vacuum_state_star(const State& L, const State& R, const Gas& gas) {
  Star s;
  s.p = 0;
  const bool lvac = !(L.rho > 0);
  const bool rvac = !(R.rho > 0);
  if (lvac && rvac) {
    s.u = 0;
  } else if (lvac) {  // right gas expands to the left: front S*R = u_R - 2 c_R/(g-1)
    const double cR = std::sqrt(gas.g * std::max(R.p, 0.0) / R.rho);
    s.u = R.u - gas.g4 * cR;
  } else {  // left gas expands to the right: front S*L = u_L + 2 c_L/(g-1)
    const double cL = std::sqrt(gas.g * std::max(L.p, 0.0) / L.rho);
    s.u = L.u + gas.g4 * cL;
  }
  return s;
}

}  // namespace

Star exact_ideal(const State& Ls, const State& Rs, double gamma, double tol, int max_iter) {
  const Gas gas(gamma);
  if (!(Ls.rho > 0) || !(Rs.rho > 0)) return vacuum_state_star(Ls, Rs, gas);
  const Side L = make_side(Ls, gas);
  const Side R = make_side(Rs, gas);
  const double du = R.u - L.u;

  Star s;
  // Vacuum generation (pressure positivity condition, Toro sec. 4.6): the rarefactions cannot meet.
  if (gas.g4 * (L.c + R.c) <= du) {
    s.p = 0;
    s.u = 0.5 * (L.u + R.u) + 0.5 * gas.g4 * (L.c - R.c);  // mean of S*L and S*R
    return s;
  }

  const double pmin = std::min(L.p, R.p);
  const double pmax = std::max(L.p, R.p);
  if (pmax <= 0) {
    // Two cold gases colliding (du < 0 here): two shocks, sqrt(A_L p) + sqrt(A_R p) = -du exactly.
    const double sa = std::sqrt(L.A) + std::sqrt(R.A);
    s.p = du * du / (sa * sa);
    s.u = 0.5 * (L.u + R.u) + 0.5 * (std::sqrt(R.A * s.p) - std::sqrt(L.A * s.p));
    return s;
  }
  // Smallest pressure the iteration may take: keeps p > 0 and every branch finite (x^z / x in the
  // rarefaction derivative stays below ~1e280). Near vacuum p* can be many decades below p_L, p_R.
  const double p_tiny = 1e-280 * pmax;

  // Adaptive start (Toro sec. 9.5) with Q_user = 2.
  const double cup = 0.25 * (L.rho + R.rho) * (L.c + R.c);
  const double ppv = std::max(0.0, 0.5 * (L.p + R.p) - 0.5 * du * cup);
  // TRRS: exact when both waves are rarefactions, positive without vacuum; needs pmin > 0.
  auto trrs = [&]() {
    const double num = L.c + R.c - 0.5 * (gamma - 1.0) * du;
    const double den = L.c / std::pow(L.p, gas.z) + R.c / std::pow(R.p, gas.z);
    return std::pow(num / den, 1.0 / gas.z);
  };
  double p;
  // PVRS for small jumps. Toro accepts it only for pmin <= ppv <= pmax; the wider window here keeps
  // the pow-free start for the small pair jumps that dominate GSPH (at 1% jumps Toro's rule sends
  // ~60% of pairs to TRRS/TSRS; the wider window measured ~25% faster with the same final accuracy).
  if (pmax <= 2.0 * pmin && 0.5 * pmin <= ppv && ppv <= 2.0 * pmax) {
    p = ppv;  // PVRS
  } else if (ppv < pmin) {
    p = trrs();
  } else {
    // TSRS with the PVRS pressure inside the shock impedances. It goes negative when a
    // strong rarefaction meets a weak shock; TRRS is the better start there.
    const double ph = std::max(ppv, p_tiny);
    const double gL = std::sqrt(L.A / (ph + L.B));
    const double gR = std::sqrt(R.A / (ph + R.B));
    p = (gL * L.p + gR * R.p - du) / (gL + gR);
    if (!(p > 0) && pmin > 0) p = trrs();
  }
  if (!(p > p_tiny)) p = p_tiny;

  // Newton iteration. f_K is increasing and concave, so a step from above lands below p* (possibly
  // below zero: then take a fixed fraction of the previous iterate) and steps from below increase
  // monotonically to p*.
  double fL = 0, dfL = 0, fR = 0, dfR = 0;
  double p_eval = p;  // where f_K and f_K' were last evaluated
  bool converged = false;
  int it = 0;
  while (true) {
    p_eval = p;
    pressure_function(p_eval, L, gas, fL, dfL);
    pressure_function(p_eval, R, gas, fR, dfR);
    if (it >= max_iter) break;  // only for max_iter <= 0: return the start value
    ++it;
    p = p_eval - (fL + fR + du) / (dfL + dfR);
    if (p > 0) {
      if (2.0 * std::abs(p - p_eval) <= tol * (p + p_eval)) {
        converged = true;
        break;
      }
    } else if (p_eval <= p_tiny) {
      p = p_tiny;  // p* < 1e-280 p_max: indistinguishable from the vacuum limit
      converged = true;
      break;
    } else {
      p = std::max(1e-3 * p_eval, p_tiny);  // overshoot from above: p* lies in (0, p_eval)
    }
    if (it >= max_iter) break;
  }
  // u* from eq. (4.9), with f_K carried from p_eval to the final p to first order (the error is
  // second order in the last Newton step).
  const double dp = p - p_eval;
  s.p = p;
  s.u = 0.5 * (L.u + R.u) + 0.5 * ((fR - fL) + (dfR - dfL) * dp);
  s.iterations = it;
  s.converged = converged;
  return s;
}

namespace {

/// van Leer (1979) Lagrangian wave speed W_K = |dp/du| across the wave (secant) and the slope Z_K
/// (tangent) of the wave curve at p, for one side. C = rho c is the Lagrangian sound speed.
///   shock (p >= p_K):      W = C sqrt(1 + (g+1)/(2g) (p - p_K)/p_K),  Z = 2 W^3 / (W^2 + C^2)
///   rarefaction (p < p_K): W = C (g-1)/(2g) (1 - p/p_K) / (1 - (p/p_K)^((g-1)/(2g))),
///                          Z = C (p/p_K)^(1 - (g-1)/(2g))
/// The shock form is written as W^2 = rho ((g+1)/2 p + (g-1)/2 p_K) so that p_K = 0 is safe.
inline void lagrangian_speeds(double p, const Side& k, const Gas& gas, double& W, double& Z) {
  if (p >= k.p) {
    const double W2 = k.rho * (0.5 * (gas.g + 1.0) * p + 0.5 * (gas.g - 1.0) * k.p);
    W = std::sqrt(W2);
    Z = 2.0 * W2 * W / (W2 + k.rc * k.rc);
  } else {
    const double x = p / k.p;
    const double xz = std::pow(x, gas.z);
    W = k.rc * gas.z * (1.0 - x) / (1.0 - xz);
    Z = k.rc * x / xz;
  }
}

}  // namespace

Star van_leer(const State& Ls, const State& Rs, double gamma, int iterations, double p_floor) {
  const Gas gas(gamma);
  if (!(Ls.rho > 0) || !(Rs.rho > 0)) return vacuum_state_star(Ls, Rs, gas);
  const Side L = make_side(Ls, gas);
  const Side R = make_side(Rs, gas);
  // Iterate above a strictly positive floor so that W and Z stay finite; p_floor = 0 means "as
  // close to zero as the iteration can go" (1e-14 of the larger pressure).
  const double pmax = std::max(L.p, R.p);
  const double floor = std::max({p_floor, 1e-14 * pmax, std::numeric_limits<double>::min()});

  Star s;
  // Start: the acoustic (linear) solution with C = rho c.
  const double zs = L.rc + R.rc;
  double p = zs > 0 ? (R.rc * L.p + L.rc * R.p - L.rc * R.rc * (R.u - L.u)) / zs : 0.0;
  p = std::max(p, floor);
  double u = zs > 0 ? (L.rc * L.u + R.rc * R.u + L.p - R.p) / zs : 0.5 * (L.u + R.u);
  for (int it = 0; it < iterations; ++it) {
    double WL, ZL, WR, ZR;
    lagrangian_speeds(p, L, gas, WL, ZL);
    lagrangian_speeds(p, R, gas, WR, ZR);
    const double usL = L.u - (p - L.p) / WL;
    const double usR = R.u + (p - R.p) / WR;
    const double zsum = ZL + ZR;
    // Newton step on u*_R(p) - u*_L(p) = 0, and the velocity where the two tangents meet.
    p = std::max(p - ZL * ZR * (usR - usL) / zsum, floor);
    u = (ZL * usL + ZR * usR) / zsum;
  }
  s.p = p;
  s.u = u;
  s.iterations = iterations > 0 ? iterations : 0;
  return s;
}

// ---------------------------------------------------------------------------------------------
// ExactSolution

ExactSolution::ExactSolution(const State& L, const State& R, double gamma) : L_(L), R_(R), gamma_(gamma) {
  L_.p = std::max(L_.p, 0.0);
  R_.p = std::max(R_.p, 0.0);
  if (!(L_.rho > 0)) L_ = State{0, L.u, 0, 0};
  if (!(R_.rho > 0)) R_ = State{0, R.u, 0, 0};
  cL_ = L_.rho > 0 ? std::sqrt(gamma * L_.p / L_.rho) : 0.0;
  cR_ = R_.rho > 0 ? std::sqrt(gamma * R_.p / R_.rho) : 0.0;
  star_ = exact_ideal(L_, R_, gamma, 1e-14, 200);
  vacuum_ = !(L_.rho > 0) || !(R_.rho > 0) || (2.0 / (gamma - 1.0)) * (cL_ + cR_) <= R_.u - L_.u;
}

Sample ExactSolution::sample_left(double xi) const {
  const Gas gas(gamma_);
  const double pm = star_.p, um = star_.u;
  const State& K = L_;
  const double c = cL_;
  if (!vacuum_ && pm > K.p) {  // left shock
    const double S = K.u - std::sqrt((0.5 * (gamma_ + 1.0) * pm + 0.5 * (gamma_ - 1.0) * K.p) / K.rho);
    if (xi <= S) return {K.rho, K.u, K.p};
    return {K.rho * (pm + gas.g6 * K.p) / (gas.g6 * pm + K.p), um, pm};
  }
  // Left rarefaction (possibly onto vacuum).
  const double head = K.u - c;
  if (xi <= head) return {K.rho, K.u, K.p};
  double tail;
  if (vacuum_) {
    tail = K.u + gas.g4 * c;  // S*L, the vacuum front
  } else {
    tail = um - c * std::pow(pm / K.p, gas.z);
    if (xi > tail) return {K.rho * std::pow(pm / K.p, 1.0 / gamma_), um, pm};
  }
  if (xi >= tail) return {0.0, 0.0, 0.0};  // vacuum
  // Inside the fan (Toro eq. 4.56).
  const double cf = gas.g5 * (c + 0.5 * (gamma_ - 1.0) * (K.u - xi));
  const double r = cf / c;
  return {K.rho * std::pow(r, gas.g4), gas.g5 * (c + 0.5 * (gamma_ - 1.0) * K.u + xi),
          K.p * std::pow(r, 2.0 * gamma_ / (gamma_ - 1.0))};
}

Sample ExactSolution::sample_right(double xi) const {
  const Gas gas(gamma_);
  const double pm = star_.p, um = star_.u;
  const State& K = R_;
  const double c = cR_;
  if (!vacuum_ && pm > K.p) {  // right shock
    const double S = K.u + std::sqrt((0.5 * (gamma_ + 1.0) * pm + 0.5 * (gamma_ - 1.0) * K.p) / K.rho);
    if (xi >= S) return {K.rho, K.u, K.p};
    return {K.rho * (pm + gas.g6 * K.p) / (gas.g6 * pm + K.p), um, pm};
  }
  const double head = K.u + c;
  if (xi >= head) return {K.rho, K.u, K.p};
  double tail;
  if (vacuum_) {
    tail = K.u - gas.g4 * c;  // S*R
  } else {
    tail = um + c * std::pow(pm / K.p, gas.z);
    if (xi < tail) return {K.rho * std::pow(pm / K.p, 1.0 / gamma_), um, pm};
  }
  if (xi <= tail) return {0.0, 0.0, 0.0};
  // Inside the fan (Toro eq. 4.63).
  const double cf = gas.g5 * (c - 0.5 * (gamma_ - 1.0) * (K.u - xi));
  const double r = cf / c;
  return {K.rho * std::pow(r, gas.g4), gas.g5 * (-c + 0.5 * (gamma_ - 1.0) * K.u + xi),
          K.p * std::pow(r, 2.0 * gamma_ / (gamma_ - 1.0))};
}

Sample ExactSolution::at(double xi) const {
  const bool lvac = !(L_.rho > 0), rvac = !(R_.rho > 0);
  if (lvac && rvac) return {0.0, 0.0, 0.0};
  if (lvac) return sample_right(xi);  // vacuum on the left of the right fan
  if (rvac) return sample_left(xi);
  return xi <= star_.u ? sample_left(xi) : sample_right(xi);
}

}  // namespace qdstar::riemann
