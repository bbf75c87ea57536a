// qdstar engine: which Riemann problem a pair solves (docs/physics.md section 7, "Pair dispatch").
// Ideal-gas pairs use the chosen ideal solver; a pair with a Tillotson particle uses the seed's
// effective-gamma ideal gas (arithmetic or geometric mean of rho c^2/P, seed eqs. 10-11) or the
// EOS-agnostic acoustic solver.
// Guard: the effective gamma is undefined for P <= 0 and blows up near P = 0 (a solid at rest), so
// such pairs fall back to the acoustic solver, which needs only rho, P and c.
#pragma once
#include <cmath>

#include "eos/eos.hpp"
#include "riemann/riemann.hpp"
#include "sph/options.hpp"

namespace qdstar::sph {

struct PairSolver {
  IdealSolver ideal = IdealSolver::kExact;
  TillotsonSolver tillotson = TillotsonSolver::kEffectiveGammaArithmetic;
  /// An effective gamma above this means P << rho c^2 (near-zero pressure): use the acoustic solver.
  double gamma_guard = 50.0;
  /// Below this relative jump in p and u (|dp| / (p_L + p_R), |du| / (c_L + c_R)) the iterative
  /// solvers are replaced by the acoustic one, whose p* then differs from the exact by O(jump^2),
  /// about 1e-4 relative at the threshold (docs/physics.md section 7, pair dispatch: the small-jump
  /// switch; it moved 1D Sod's L1 by 2e-5 of itself). 0 disables it.
  double small_jump = 1e-2;

  static riemann::Star ideal_solve(IdealSolver s, riemann::State L, riemann::State R, double g) {
    switch (s) {
      case IdealSolver::kVanLeer: return riemann::van_leer(L, R, g);
      case IdealSolver::kAcoustic: return riemann::acoustic(L, R);
      case IdealSolver::kExact: break;
    }
    return riemann::exact_ideal(L, R, g, 1e-12, 30);
  }

  /// L, R: reconstructed states (rho, u, p) with c set from the particles. gL, gR: each particle's
  /// gamma (the ideal-gas gamma, or the effective gamma of a Tillotson particle). tillotson_pair:
  /// at least one of the two is a Tillotson material.
  /// The jump between L and R is small enough for the acoustic solver (see small_jump).
  bool small(const riemann::State& L, const riemann::State& R) const {
    return std::abs(L.p - R.p) <= small_jump * (L.p + R.p) && std::abs(L.u - R.u) <= small_jump * (L.c + R.c);
  }

  riemann::Star solve(riemann::State L, riemann::State R, double gL, double gR, bool tillotson_pair) const {
    if (!tillotson_pair) {
      const double g = 0.5 * (gL + gR);
      L.c = std::sqrt(g * L.p / L.rho);
      R.c = std::sqrt(g * R.p / R.rho);
      if (small(L, R)) return riemann::acoustic(L, R);
      return ideal_solve(ideal, L, R, g);
    }
    if (tillotson == TillotsonSolver::kAcoustic || L.p <= 0 || R.p <= 0 || gL > gamma_guard ||
        gR > gamma_guard)
      return riemann::acoustic(L, R);
    const double g = tillotson == TillotsonSolver::kEffectiveGammaGeometric ? std::sqrt(gL * gR)
                                                                                   : 0.5 * (gL + gR);
    L.c = std::sqrt(g * L.p / L.rho);
    R.c = std::sqrt(g * R.p / R.rho);
    if (small(L, R)) return riemann::acoustic(L, R);
    return riemann::exact_ideal(L, R, g, 1e-12, 30);
  }
};

}  // namespace qdstar::sph
