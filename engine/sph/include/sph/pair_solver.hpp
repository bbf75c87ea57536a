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
  bool small(const riemann::State& L, const riemann::State& R) const {
    return std::abs(L.p - R.p) <= small_jump * (L.p + R.p) && std::abs(L.u - R.u) <= small_jump * (L.c + R.c);
  }

  /// The closed-form part of the dispatch, without branches (the vectorised pair loop calls it).
  /// L, R: reconstructed states (rho, u, p) with c set from the particles. gL, gR: each particle's
  /// gamma (the ideal-gas gamma, or the effective gamma of a Tillotson particle). tillotson_pair:
  /// at least one of the two is a Tillotson material. Sets st to the acoustic solution, L.c and R.c
  /// to the sound speeds the pair uses, g to the pair's gamma, and returns true where an iterative
  /// solver (iterate()) must replace st.
  bool closed_form(riemann::State& L, riemann::State& R, double gL, double gR, bool tillotson_pair, double& g,
                   riemann::Star& st) const {
    // A Tillotson pair near zero pressure (or with the acoustic choice) keeps the particles' c.
    const bool keep_c = tillotson_pair && (tillotson == TillotsonSolver::kAcoustic || L.p <= 0 || R.p <= 0 ||
                                           gL > gamma_guard || gR > gamma_guard);
    const bool geometric = tillotson_pair && tillotson == TillotsonSolver::kEffectiveGammaGeometric;
    g = geometric ? std::sqrt(gL * gR) : 0.5 * (gL + gR);
    L.c = keep_c ? L.c : std::sqrt(g * L.p / L.rho);
    R.c = keep_c ? R.c : std::sqrt(g * R.p / R.rho);
    st = riemann::acoustic(L, R);
    const bool acoustic_choice = !tillotson_pair && ideal == IdealSolver::kAcoustic;
    return !keep_c && !acoustic_choice && !small(L, R);
  }

  /// The iterative solvers, where closed_form() returned true (L, R and g as it left them).
  riemann::Star iterate(const riemann::State& L, const riemann::State& R, double g, bool tillotson_pair) const {
    if (tillotson_pair) return riemann::exact_ideal(L, R, g, 1e-12, 30);
    return ideal_solve(ideal, L, R, g);
  }

  riemann::Star solve(riemann::State L, riemann::State R, double gL, double gR, bool tillotson_pair) const {
    double g;
    riemann::Star st;
    if (closed_form(L, R, gL, gR, tillotson_pair, g, st)) st = iterate(L, R, g, tillotson_pair);
    return st;
  }
};

}  // namespace qdstar::sph
