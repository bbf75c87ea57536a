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

  /// The solver choices as numbers (1 or 0) beside the two thresholds, for closed_form().
  struct Dispatch {
    double tillotson_acoustic = 0;  ///< Tillotson pairs use the acoustic solver
    double geometric = 0;           ///< Tillotson pairs take the geometric mean of the gammas
    double ideal_acoustic = 0;      ///< ideal-gas pairs use the acoustic solver
    double gamma_guard = 50.0, small_jump = 1e-2;
  };
  Dispatch dispatch() const {
    Dispatch d;
    d.tillotson_acoustic = tillotson == TillotsonSolver::kAcoustic ? 1.0 : 0.0;
    d.geometric = tillotson == TillotsonSolver::kEffectiveGammaGeometric ? 1.0 : 0.0;
    d.ideal_acoustic = ideal == IdealSolver::kAcoustic ? 1.0 : 0.0;
    d.gamma_guard = gamma_guard;
    d.small_jump = small_jump;
    return d;
  }

  /// What closed_form() finds for a pair.
  struct ClosedForm {
    riemann::Star st;       ///< the acoustic solution
    double cL = 0, cR = 0;  ///< the sound speeds the pair uses, m/s
    /// The pair's gamma, negative where an iterative solver (iterate(), with -g) must replace st.
    double g = 0;
  };

  /// The closed-form part of the dispatch, without branches: the vectorised pair pass calls it
  /// (sph/gsph_block.cpp). Every choice is a select between two values of the pair (a select between
  /// the constants 0 and 1 becomes a bool conversion that GCC does not vectorise); the arguments come
  /// by value (see gsph_interface()). L, R: reconstructed states (rho, u, p) with c set from the
  /// particles. gL, gR: each particle's gamma (the ideal-gas gamma, or the effective gamma of a
  /// Tillotson particle). tillotson_pair: > 0 where at least one of the two is a Tillotson material.
  [[gnu::always_inline]] static ClosedForm closed_form(riemann::State L, riemann::State R, double gL, double gR,
                                                       double tillotson_pair, const Dispatch& d) {
    ClosedForm out;
    const double g_mean = 0.5 * (gL + gR), g_geometric = std::sqrt(gL * gR);
    const double g = tillotson_pair > 0 ? (d.geometric > 0 ? g_geometric : g_mean) : g_mean;
    // A Tillotson pair near zero pressure (the effective gamma undefined or huge), or with the
    // acoustic choice, keeps the particles' c and the acoustic solution.
    auto keep = [&](double kept, double other) {
      return tillotson_pair > 0
                 ? (d.tillotson_acoustic > 0
                        ? kept
                        : (L.p <= 0 ? kept
                                    : (R.p <= 0 ? kept
                                                : (gL > d.gamma_guard ? kept : (gR > d.gamma_guard ? kept : other)))))
                 : other;
    };
    const double sL = std::sqrt(g * L.p / L.rho), sR = std::sqrt(g * R.p / R.rho);
    L.c = keep(L.c, sL);
    R.c = keep(R.c, sR);
    out.cL = L.c;
    out.cR = R.c;
    out.st = riemann::acoustic(L, R);
    // Small jumps take the acoustic solution; the others iterate (the sign of g says which).
    const double by_jump = std::abs(L.p - R.p) <= d.small_jump * (L.p + R.p)
                               ? (std::abs(L.u - R.u) <= d.small_jump * (L.c + R.c) ? g : -g)
                               : -g;
    out.g = keep(g, tillotson_pair > 0 ? by_jump : (d.ideal_acoustic > 0 ? g : by_jump));
    return out;
  }

  /// The iterative solvers, where closed_form() returned true (L, R and g as it left them).
  riemann::Star iterate(const riemann::State& L, const riemann::State& R, double g, bool tillotson_pair) const {
    if (tillotson_pair) return riemann::exact_ideal(L, R, g, 1e-12, 30);
    return ideal_solve(ideal, L, R, g);
  }

  riemann::Star solve(riemann::State L, riemann::State R, double gL, double gR, bool tillotson_pair) const {
    const ClosedForm cf = closed_form(L, R, gL, gR, tillotson_pair ? 1.0 : 0.0, dispatch());
    if (cf.g > 0) return cf.st;
    L.c = cf.cL;
    R.c = cf.cR;
    return iterate(L, R, -cf.g, tillotson_pair);
  }
};

}  // namespace qdstar::sph
