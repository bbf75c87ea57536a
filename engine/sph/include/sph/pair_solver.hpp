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

  /// The jump between L and R is small enough for the acoustic solver (see small_jump).
  [[gnu::always_inline]] bool small(const riemann::State L, const riemann::State R) const {
    return std::abs(L.p - R.p) <= small_jump * (L.p + R.p) && std::abs(L.u - R.u) <= small_jump * (L.c + R.c);
  }

  /// What closed_form() finds for a pair.
  struct ClosedForm {
    riemann::Star st;       ///< the acoustic solution
    double cL = 0, cR = 0;  ///< the sound speeds the pair uses, m/s
    double g = 0;           ///< the pair's gamma
    double iterate = 0;     ///< 1: an iterative solver (iterate()) must replace st; 0: st is the answer
  };

  /// The closed-form part of the dispatch, without branches (the vectorised pair loop calls it; its
  /// arguments by value, and every choice a select on a comparison, see gsph_interface()). L, R:
  /// reconstructed states (rho, u, p) with c set from the particles. gL, gR: each particle's gamma
  /// (the ideal-gas gamma, or the effective gamma of a Tillotson particle). tillotson_pair: nonzero
  /// where at least one of the two is a Tillotson material.
  [[gnu::always_inline]] ClosedForm closed_form(riemann::State L, riemann::State R, double gL, double gR,
                                                double tillotson_pair) const {
    ClosedForm out;
    // A Tillotson pair near zero pressure (or with the acoustic choice) keeps the particles' c.
    const double near_zero =
        L.p <= 0 ? 1.0 : (R.p <= 0 ? 1.0 : (gL > gamma_guard ? 1.0 : (gR > gamma_guard ? 1.0 : 0.0)));
    const double keep_c =
        tillotson_pair != 0 ? (tillotson == TillotsonSolver::kAcoustic ? 1.0 : near_zero) : 0.0;
    const double g_mean = 0.5 * (gL + gR);
    out.g = tillotson == TillotsonSolver::kEffectiveGammaGeometric ? (tillotson_pair != 0 ? std::sqrt(gL * gR) : g_mean)
                                                                    : g_mean;
    L.c = keep_c != 0 ? L.c : std::sqrt(out.g * L.p / L.rho);
    R.c = keep_c != 0 ? R.c : std::sqrt(out.g * R.p / R.rho);
    out.cL = L.c;
    out.cR = R.c;
    out.st = riemann::acoustic(L, R);
    const double acoustic_choice = ideal == IdealSolver::kAcoustic ? (tillotson_pair != 0 ? 0.0 : 1.0) : 0.0;
    const double is_small = std::abs(L.p - R.p) <= small_jump * (L.p + R.p)
                                ? (std::abs(L.u - R.u) <= small_jump * (L.c + R.c) ? 1.0 : 0.0)
                                : 0.0;
    out.iterate = keep_c != 0 ? 0.0 : (acoustic_choice != 0 ? 0.0 : (is_small != 0 ? 0.0 : 1.0));
    return out;
  }

  /// The iterative solvers, where closed_form() returned true (L, R and g as it left them).
  riemann::Star iterate(const riemann::State& L, const riemann::State& R, double g, bool tillotson_pair) const {
    if (tillotson_pair) return riemann::exact_ideal(L, R, g, 1e-12, 30);
    return ideal_solve(ideal, L, R, g);
  }

  riemann::Star solve(riemann::State L, riemann::State R, double gL, double gR, bool tillotson_pair) const {
    const ClosedForm cf = closed_form(L, R, gL, gR, tillotson_pair ? 1.0 : 0.0);
    if (cf.iterate == 0) return cf.st;
    L.c = cf.cL;
    R.c = cf.cR;
    return iterate(L, R, cf.g, tillotson_pair);
  }
};

}  // namespace qdstar::sph
