// qdstar engine: one-dimensional Riemann solvers for the pair interaction of Godunov SPH.
// A solver is a pure function of the left and right states returning {p*, u*}.
// Units: rho kg/m^3, u (velocity along the pair axis) m/s, p Pa, c m/s.
#pragma once

namespace qdstar::riemann {

/// One side of the pair problem. "Left" is the side at smaller s along the axis.
struct State {
  double rho = 0;  ///< density, kg/m^3, > 0
  double u = 0;    ///< velocity along the axis, m/s
  double p = 0;    ///< pressure, Pa (may be <= 0 for the acoustic solver)
  double c = 0;    ///< sound speed, m/s, > 0 (used by the acoustic solver and the guesses)
};
// The ideal-gas solvers (exact_ideal, van_leer, ExactSolution) derive c = sqrt(gamma p / rho) from
// rho, p and gamma and ignore State::c, so that the result is the exact (or van Leer) solution for
// that gamma even if the caller's c is stale. They treat p < 0 as p = 0 (cold gas); a side with
// rho <= 0 is a vacuum state (Toro sec. 4.6).

struct Star {
  double p = 0;   ///< interface pressure, Pa
  double u = 0;   ///< interface velocity, m/s
  int iterations = 0;
  bool converged = true;  ///< false when an iterative solver stopped at max_iter before reaching tol
};

/// Exact ideal-gas solver (Toro ch. 4): Newton on f_L + f_R + du = 0 from a PVRS/TRRS start, relative
/// tolerance `tol` on p. Vacuum generation returns p* = 0 and the vacuum-front-averaged u*.
/// (Start: PVRS for small jumps, else TRRS or TSRS, Toro's adaptive choice. Convergence test:
/// 2|p_k - p_k-1|/(p_k + p_k-1) <= tol.) Never throws or allocates; `iterations` counts Newton
/// updates (0 for vacuum and the closed-form cold case p_L = p_R = 0).
Star exact_ideal(const State& L, const State& R, double gamma, double tol = 1e-10, int max_iter = 50);

/// van Leer (1979) Lagrangian two-shock iteration (the GSPH classic); p* floored at p_floor >= 0.
/// Starts from the acoustic solution and takes exactly `iterations` Newton-like steps on
/// u*_L(p) = u*_R(p) with the Lagrangian wave speeds W_K (shock form for p >= p_K, rarefaction form
/// below), so it converges to exact_ideal as iterations grow. p_floor = 0 iterates down to 1e-14 of
/// the larger pressure. `converged` is left true (no test is made).
Star van_leer(const State& L, const State& R, double gamma, int iterations = 5, double p_floor = 0.0);

/// EOS-agnostic Lagrangian acoustic solver (needs only rho, p, c; works for p < 0):
/// impedances Z = rho c, u* = (Z_L u_L + Z_R u_R + p_L - p_R)/(Z_L + Z_R), p* from either side:
/// p* = (Z_R p_L + Z_L p_R + Z_L Z_R (u_L - u_R))/(Z_L + Z_R). Requires Z_L + Z_R > 0.
/// Inline and branch-free: the vectorised pair loops call it.
[[gnu::always_inline]] inline Star acoustic(const State L, const State R) {
  const double ZL = L.rho * L.c;
  const double ZR = R.rho * R.c;
  const double inv = 1.0 / (ZL + ZR);
  Star s;
  s.u = (ZL * L.u + ZR * R.u + L.p - R.p) * inv;
  s.p = (ZR * L.p + ZL * R.p + ZL * ZR * (L.u - R.u)) * inv;
  s.iterations = 0;
  return s;
}

/// Full self-similar exact solution of the ideal-gas Riemann problem, for verification.
struct Sample {
  double rho = 0, u = 0, p = 0;
};
class ExactSolution {
 public:
  ExactSolution(const State& L, const State& R, double gamma);
  /// The state at similarity coordinate xi = (x - x_interface)/t; {0, 0, 0} inside a vacuum.
  Sample at(double xi) const;
  double p_star() const { return star_.p; }
  double u_star() const { return star_.u; }
  /// True when the two rarefactions open a vacuum between them (or a side is a vacuum state).
  bool vacuum() const { return vacuum_; }

 private:
  Sample sample_left(double xi) const;
  Sample sample_right(double xi) const;

  State L_, R_;
  double gamma_;
  Star star_;
  double cL_ = 0, cR_ = 0;  ///< ideal-gas sound speeds of the data states
  bool vacuum_ = false;
};

}  // namespace qdstar::riemann
