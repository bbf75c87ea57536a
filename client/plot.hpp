// qdstar client: the Q_D* curve as a self-contained SVG (like Fig. 1 of Benz & Asphaug 1999): Q_D*
// (J/kg, erg/g on the right axis) against target radius (km) on log-log axes, the points with 1-sigma
// error bars (filled: converged, open: resolution-limited), the server's Benz-Asphaug fit, and the
// reference laws of shared/reference/physics.md section 5 (mirrored from engine/analysis/scaling.cpp,
// which the client does not link):
//  - BA99: Q_D* = Q0 (R/1 cm)^a + B rho (R/1 cm)^b, cgs (erg/g, rho in g/cm^3; 1 erg/g = 1e-4 J/kg),
//    basalt (rho = 2.7 g/cm^3) at 3 km/s (3.5e7 erg/g, -0.38, 0.3, 1.36) and 5 km/s (9.0e7, -0.36, 0.5, 1.36).
//  - LS12: Q*_RD(gamma=1) = c* (4/5) pi rho1 G R_C1^2 (rho1 = 1000 kg/m^3, R_C1 the radius of M_tot at
//    rho1), times the mass-ratio factor [(g+1)^2/(4g)]^(2/(3 mubar) - 1) and the oblique-impact factor
//    (mu/mu_alpha)^(2 - 3 mubar/2); M_lr/M_tot = 1 - Q_R/(2 Q'*_RD) (super-catastrophic beyond 1.8).
//    Plotted as the target-centric Q = m_p v^2/(2 M_t) at which M_lr = M_t/2, for an impactor of the
//    target's density at the query's speed and angle: c* = 1.9, mubar = 0.36 (strengthless planets) and
//    c* = 5, mubar = 0.37 (small bodies).
#pragma once
#include <string>

#include "qdstar/v1/service.pb.h"

namespace qdstar::client {

struct Ba99Params {
  double q0;  ///< erg/g
  double a;
  double B;  ///< erg cm^3 / g^2
  double b;
};
inline constexpr Ba99Params kBa99Basalt3kms{3.5e7, -0.38, 0.3, 1.36};
inline constexpr Ba99Params kBa99Basalt5kms{9.0e7, -0.36, 0.5, 1.36};
inline constexpr double kBa99BasaltDensity = 2700.0;  // kg/m^3

struct Ls12Params {
  double c_star;
  double mubar;
};
inline constexpr Ls12Params kLs12Strengthless{1.9, 0.36};
inline constexpr Ls12Params kLs12SmallBodies{5.0, 0.37};
inline constexpr double kLs12Rho1 = 1000.0;  // kg/m^3
inline constexpr double kG = 6.67430e-11;    // m^3 kg^-1 s^-2 (as engine/gravity)

/// BA99 Q_D*, J/kg, of a target of radius radius_m (m) and density rho (kg/m^3).
double ba99_qdstar(double radius_m, double rho, const Ba99Params& p);
/// LS12 Q'*_RD (J/kg) of a target (m_t kg, r_t m) hit by an impactor (m_p, r_p) at angle_rad from head-on.
double ls12_qrd_star(double m_t, double m_p, double r_t, double r_p, double angle_rad, const Ls12Params& p);
/// LS12 as a target-centric Q_D* (J/kg): the Q = m_p v^2/(2 M_t) of the smallest impactor (same density)
/// at speed (m/s) and angle (degrees) that leaves M_lr = M_t/2; NaN when none up to m_p = M_t does.
double ls12_qdstar(double radius_m, double rho, double speed, double angle_degrees, const Ls12Params& p);
/// Reference density (kg/m^3) of the named Tillotson materials (engine/eos); NaN for other names.
double material_density(const std::string& material);
/// The server's fit at radius_m (m), J/kg; NaN when the curve has no fit.
double fit_qdstar(const v1::BenzAsphaugFit& fit, double radius_m);

/// Axes of the plot: whole decades of radius (km) and Q_D* (J/kg), and the plot frame in pixels.
struct PlotAxes {
  int x_min = -5, x_max = 3;                                                   ///< log10 of radius in km
  int y_min = 1, y_max = 8;                                                    ///< log10 of Q_D* in J/kg
  static constexpr double kWidth = 860, kHeight = 620;                         // px
  static constexpr double kLeft = 90, kRight = 790, kTop = 60, kBottom = 550;  // frame, px
  double x(double radius_km) const;                                            ///< pixel column of a radius (km)
  double y(double q) const;                                                    ///< pixel row of a Q_D* (J/kg)
};
/// Whole decades covering 1e-5..1e3 km and the points' radii, and the points (+-1 sigma) and the BA99
/// curves in Q_D* (the fit and LS12 are clipped to that).
PlotAxes plot_axes(const v1::QdstarCurve& curve);

/// The whole SVG document. Circles are written as <circle cx="%.2f" cy="%.2f" .../>.
std::string curve_svg(const v1::QdstarCurve& curve, const v1::QueryCurveRequest& query);

}  // namespace qdstar::client
