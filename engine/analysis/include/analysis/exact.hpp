// qdstar engine: exact reference solutions for the verification problems (docs/physics.md section 9,
// boundaries and scenes).
// Pure functions (and one cached profile) of position and time; every problem here is dimensionless.
//  - Riemann / shock tube: wraps riemann::ExactSolution at (x - x0)/t.
//  - Noh (1987) implosion in d = 1, 2, 3 (planar, cylindrical, spherical).
//  - Sedov-Taylor point blast in uniform density, d = 1, 2, 3, from the self-similar ODEs
//    (Sedov 1959; Landau & Lifshitz, Fluid Mechanics sec. 106) integrated numerically.
//  - Gresho & Chan (1990) vortex (the form with rho = 1, P(0) = 5 used by Liska & Wendroff 2003).
#pragma once
#include <vector>

#include "riemann/riemann.hpp"

namespace qdstar::analysis {

/// A point of a one-dimensional (planar or radial) flow: density, velocity along +x or +r, pressure.
struct FlowSample {
  double rho = 0;
  double v = 0;  ///< velocity along +x (shock tube) or radial velocity v_r (Noh, Sedov)
  double p = 0;
};

/// Ideal-gas shock tube with the discontinuity at x0 at t = 0: the exact state at (x, t).
/// t <= 0 returns the initial state (left for x <= x0).
FlowSample shock_tube_exact(const riemann::State& left, const riemann::State& right, double gamma,
                            double x0, double x, double t);

// ---------------------------------------------------------------------------------------------
/// Noh implosion: rho0 = 1, v = -1 (towards the origin), P0 = 0; r = |x| in d = 1 (the slab is
/// symmetric about x = 0, v_r = -1 means towards it). Strong shock moving out at
///   D = (gamma - 1)/2,
/// post-shock (r <= D t): rho = ((g+1)/(g-1))^d, v = 0, p = (g+1)/2 ((g+1)/(g-1))^(d-1)
///                        (= (g-1)/2 rho_post, i.e. specific internal energy 1/2);
/// pre-shock (r > D t):   rho = (1 + t/r)^(d-1), v = -1, p = 0.
/// t <= 0 returns the initial state (v = 0 at r = 0). d outside 1..3 returns a zero sample.
FlowSample noh_exact(int d, double gamma, double r, double t);
/// The Noh shock radius D t.
double noh_shock_radius(double gamma, double t);

// ---------------------------------------------------------------------------------------------
/// Sedov-Taylor blast: energy E released at r = 0 at t = 0 into gas of uniform density rho and zero
/// pressure. R(t) = xi0 (E t^2 / rho)^(1/(d+2)). E is the total energy: of the whole slab per unit
/// area in d = 1 (both sides of x = 0), per unit length in d = 2, in d = 3.
/// Self-similar variables lambda = r/R, U = dR/dt = (2/(d+2)) R/t:
///   v = U f(lambda), rho = rho0 g(lambda), p = rho0 U^2 h(lambda),
/// with strong-shock values f(1) = h(1) = 2/(gamma+1), g(1) = (gamma+1)/(gamma-1). With V = f/lambda
/// and the energy integral (no energy flux through any sphere lambda = const; Sedov 1959, Landau &
/// Lifshitz sec. 106) Z = h/(g lambda^2) = (gamma-1) V^2 (1-V) / (2 (gamma V - 1)), the ODEs reduce
/// to quadratures in tau = ln(V - 1/gamma), which run stably to the centre (V -> 1/gamma). (Marching
/// the ODEs inwards in lambda instead is unstable: an error mode grows towards the centre.) The
/// profile is tabulated down to lambda = 1e-7 (cubic Hermite in ln lambda); below that the central
/// power laws (V -> 1/gamma, g ~ lambda^(d/(gamma-1)), h -> const) are used.
/// xi0 follows from E = alpha^2 xi0^(d+2) E omega_d int_0^1 (g f^2/2 + h/(gamma-1)) lambda^(d-1)
/// dlambda with alpha = 2/(d+2), omega_d = 2, 2 pi, 4 pi.
class SedovSolution {
 public:
  /// d in 1..3, 1 < gamma < 3, E > 0, rho > 0; throws InvalidInput otherwise (not a hot-loop
  /// object). (For gamma >= 3 the standard solution can have a singular point; not needed here.)
  SedovSolution(int d, double gamma, double E, double rho);
  double xi0() const { return xi0_; }
  double shock_radius(double t) const;
  double shock_speed(double t) const;  ///< dR/dt
  /// The state at radius r >= 0 and time t > 0; ambient (rho, 0, 0) beyond the shock.
  FlowSample at(double r, double t) const;
  /// The dimensionless profile at lambda = r/R in (0, 1].
  struct Profile {
    double f = 0, g = 0, h = 0;
  };
  Profile profile(double lambda) const;
  /// int_0^1 (g f^2/2 + h/(gamma-1)) lambda^(d-1) dlambda, from the ODE integration.
  double energy_integral() const { return energy_integral_; }

 private:
  int d_;
  double gamma_, E_, rho_;
  double xi0_ = 0;
  double energy_integral_ = 0;
  // Table in s = ln(lambda), increasing from the centre (s_[0] < ln 1e-7) to the shock (s = 0):
  // V = f/lambda, ln g, ln h and their derivatives with respect to s.
  std::vector<double> s_, V_, lg_, lh_, Vs_, lgs_, lhs_;
};

// ---------------------------------------------------------------------------------------------
/// Gresho-Chan vortex (2D, rho = 1): azimuthal velocity and the pressure that balances it,
/// dP/dr = rho v_phi^2 / r, P(0) = 5:
///   v_phi = 5r (r < 0.2), 2 - 5r (0.2 <= r < 0.4), 0 beyond;
///   P = 5 + 12.5 r^2;  9 + 12.5 r^2 - 20 r + 4 ln(5r);  3 + 4 ln 2.
double gresho_v_phi(double r);
double gresho_pressure(double r);
/// Cartesian velocity at (x, y) about the origin: (-v_phi y/r, v_phi x/r), 0 at the origin.
struct Vec2 {
  double x = 0, y = 0;
};
Vec2 gresho_velocity(double x, double y);

}  // namespace qdstar::analysis
