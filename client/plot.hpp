// qdstar client: the Q_D* curve as a self-contained SVG (like Fig. 1 of Benz & Asphaug 1999): Q_D*
// (J/kg, erg/g on the right axis) against target radius (km) on log-log axes, the points with 1-sigma
// error bars (filled: converged, open: resolution-limited), the server's Benz-Asphaug fit, and the
// reference laws (docs/physics.md section 10b, "Q_D* search") as the server samples them (QdstarCurve.references,
// from engine/analysis/scaling; the client computes no physics):
// BA99 basalt at 3 and 5 km/s and LS12 (c* = 1.9 and 5) for the query's speed and angle: see
// engine/analysis/scaling.hpp for the laws and engine/analysis/qdstar_curve.hpp for how the server samples them.
#pragma once
#include <string>

#include "qdstar/v1/service.pb.h"

namespace qdstar::client {

/// A reference law of the curve (sampled by the server) at radius_m (m), J/kg: linear in log-log
/// between its samples; NaN outside them or where a neighbouring sample is not positive.
double reference_qdstar(const v1::ReferenceLaw& law, double radius_m);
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
