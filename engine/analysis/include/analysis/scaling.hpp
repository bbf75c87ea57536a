// qdstar engine: reference catastrophic-disruption laws (docs/physics.md section 10b, "Q_D* search"), SI in
// and out.
//  - Definitions: Q = m_p v^2 / (2 M_t) (Benz & Asphaug 1999, Icarus 142, 5) and
//    Q_R = mu v^2 / (2 M_tot), mu = m_p M_t / M_tot (Leinhardt & Stewart 2012, ApJ 745, 79, eq. 2).
//  - Benz & Asphaug 1999 (BA99) fit, cgs with R in cm: Q_D* = Q0 (R/1 cm)^a + B rho (R/1 cm)^b
//    (erg/g; 1 erg/g = 1e-4 J/kg), basalt at 3 and 5 km/s.
//  - Leinhardt & Stewart 2012 (LS12): Q*_RD(gamma=1) = c* (4/5) pi rho1 G R_C1^2 (eq. 28, rho1 =
//    1000 kg/m^3, R_C1 the radius of M_tot at rho1); mass-ratio factor [(g+1)^2/(4g)]^(2/(3 mubar)-1),
//    g = m_p/M_t (eq. 23); oblique impacts (eqs. 11-15): interacting length l = (R_t + R_p)(1 - b),
//    b = sin(angle), interacting fraction alpha = (3 R_p l^2 - l^3)/(4 R_p^3) for l < 2 R_p (else 1),
//    mu_alpha = alpha m_p M_t/(alpha m_p + M_t), Q'*_RD = Q*_RD (mu/mu_alpha)^(2 - 3 mubar/2)
//    (eq. 15, as published); universal law M_lr/M_tot = 1 - Q_R/(2 Q'*_RD) (eq. 5) for
//    Q_R < 1.8 Q'*_RD, else 0.1 (Q_R/(1.8 Q'*_RD))^-1.5 (super-catastrophic, eq. 44).
// G is gravity::kG throughout.
#pragma once

namespace qdstar::analysis {

/// Benz & Asphaug (1999) target-centric specific impact energy Q = m_p v^2 / (2 M_t), J/kg.
double specific_impact_energy(double m_impactor, double m_target, double speed);
/// Leinhardt & Stewart (2012) reduced-mass specific impact energy Q_R = mu v^2 / (2 M_tot), J/kg.
double reduced_specific_impact_energy(double m_impactor, double m_target, double speed);

// ---------------------------------------------------------------------------------------------
/// BA99 fit parameters (their Table III, cgs).
struct Ba99Params {
  double q0;  ///< strength coefficient Q0, erg/g
  double a;   ///< strength exponent, dimensionless
  double B;   ///< gravity coefficient, erg cm^3 g^-2 (multiplies rho in g/cm^3)
  double b;   ///< gravity exponent, dimensionless
};
inline constexpr Ba99Params kBa99Basalt3kms{3.5e7, -0.38, 0.3, 1.36};
inline constexpr Ba99Params kBa99Basalt5kms{9.0e7, -0.36, 0.5, 1.36};

/// BA99 Q_D* of a target of radius radius_m (m) and density rho_kg_m3 (kg/m^3), J/kg. The evaluated
/// BA99 values (555 J/kg at 1 km, 3 km/s, ...: tests/engine/analysis/test_scaling.cpp) are for
/// rho = 2700 kg/m^3.
double ba99_qdstar(double radius_m, double rho_kg_m3, const Ba99Params& p);

// ---------------------------------------------------------------------------------------------
/// LS12 material parameters: c* (dimensionless disruption energy in units of the binding energy-like
/// scale (4/5) pi rho1 G R_C1^2) and mubar (the velocity exponent of the coupling parameter).
struct Ls12Params {
  double c_star;  ///< dimensionless
  double mubar;   ///< dimensionless
};
inline constexpr Ls12Params kLs12SmallBodies{5.0, 0.37};
inline constexpr Ls12Params kLs12Strengthless{1.9, 0.36};

/// rho1 of LS12, kg/m^3.
inline constexpr double kLs12Rho1 = 1000.0;

/// Head-on, equal-mass Q*_RD(gamma=1) = c* (4/5) pi rho1 G R_C1^2 for total mass m_total (kg), J/kg.
double ls12_qrd_star_equal_mass(double m_total, double c_star);
/// Head-on Q*_RD with the mass-ratio factor, J/kg.
double ls12_qrd_star_head_on(double m_target, double m_impactor, const Ls12Params& p);
/// Interacting mass fraction alpha of the impactor (LS12 eqs. 11-12): radii in m, angle_rad the impact
/// angle from head-on (b = sin(angle)); dimensionless in [0, 1].
double ls12_interacting_fraction(double r_target, double r_impactor, double angle_rad);
/// Oblique-impact factor (mu/mu_alpha)^(2 - 3 mubar/2) >= 1 (1 for head-on).
double ls12_angle_factor(double m_target, double m_impactor, double r_target, double r_impactor,
                         double angle_rad, double mubar);
/// Q'*_RD = Q*_RD(head-on, mass ratio) x angle factor, J/kg.
double ls12_qrd_star(double m_target, double m_impactor, double r_target, double r_impactor,
                     double angle_rad, const Ls12Params& p);
/// Universal law: M_lr/M_tot for a given Q_R and Q'*_RD (J/kg), dimensionless.
double ls12_lr_fraction(double q_r, double qrd_star_prime);

/// The BA99-style Q = m_p v^2/(2 M_t) (J/kg) at which the LS12 law predicts M_lr = M_t/2 for a target of
/// radius target_radius (m) and density rho (kg/m^3), an impactor of the same density, impact speed
/// speed (m/s) and angle angle_rad. The impactor mass is found by bisection in log(m_p/M_t) over
/// (1e-12, 1]: the smallest impactor (of that speed) that halves the target. Throws InvalidInput if no
/// impactor up to the target's own mass does.
double ls12_qdstar_target(double target_radius, double rho, double speed, double angle_rad, double c_star,
                          double mubar);

}  // namespace qdstar::analysis
