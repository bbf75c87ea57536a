// Unit tests of engine/eos: ideal gas, Tillotson (raw, derivatives, c^2, tension policy), effective
// gamma, named materials and the material table. Hugoniot tests are in test_hugoniot.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "eos/eos.hpp"

namespace qdstar::eos {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Material named(const std::string& name) {
  Material m;
  EXPECT_TRUE(named_material(name, m)) << name;
  return m;
}

TillotsonParams basalt() { return named("basalt").till; }

/// A policy that changes nothing: raw tension kept, no cut, no c^2 floor beyond kC2Min.
TensionPolicy no_policy() {
  TensionPolicy p;
  p.p_floor = -kInf;
  p.eta_cut = 0.0;
  p.c2_floor_fraction = 0.0;
  return p;
}

double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

// ---- ideal gas -------------------------------------------------------------------------------------

TEST(IdealGas, PressureAndSoundSpeed) {
  const IdealGas g{1.4};
  EXPECT_DOUBLE_EQ(ideal_pressure(g, 1.0, 2.5), 1.0);
  EXPECT_DOUBLE_EQ(ideal_pressure(g, 0.125, 2.0), 0.1);
  const State s = ideal_state(g, 1.0, 2.5);
  EXPECT_DOUBLE_EQ(s.p, 1.0);
  EXPECT_DOUBLE_EQ(s.c2, 1.4);  // gamma P/rho
  const IdealGas g53{5.0 / 3.0};
  const State s2 = ideal_state(g53, 4.0, 0.75);  // P = (2/3) 4 0.75 = 2, c2 = (5/3) 2/4
  EXPECT_DOUBLE_EQ(s2.p, 2.0);
  EXPECT_NEAR(s2.c2, 5.0 / 6.0, 1e-15);
}

TEST(IdealGas, EvaluateDispatchesAndClampsNegativeEnergy) {
  Material m;
  m.name = "ideal_gas";
  m.kind = Kind::kIdealGas;
  m.ideal.gamma = 1.4;
  const State s = evaluate(m, 1.0, 2.5);
  EXPECT_DOUBLE_EQ(s.p, 1.0);
  EXPECT_DOUBLE_EQ(s.c2, 1.4);
  const State neg = evaluate(m, 1.0, -3.0);  // u < 0 is treated as 0
  EXPECT_EQ(neg.p, 0.0);
  EXPECT_GT(neg.c2, 0.0);
  EXPECT_EQ(ideal_pressure(m.ideal, 1.0, -3.0), 0.0);
}

// ---- Tillotson raw: basalt test vectors (eta, u, P) (docs/physics.md section 8, Tillotson EOS) ------------

struct Vector {
  double eta, u, p;
};

TEST(Tillotson, BasaltTestVectors) {
  const TillotsonParams t = basalt();
  const std::vector<Vector> vectors = {
      {1.00, 0.0, 0.0},      {1.20, 0.0, 6.408e9},   {0.90, 0.0, -2.403e9},
      {1.00, 1e6, 5.3917e9}, {1.50, 1e7, 1.00476e11}, {2.00, 1e8, 1.09385e12},
      {0.50, 1e7, 1.4122e10}, {0.50, 3e7, 2.05778e10}, {0.10, 3e7, 4.050e9},
  };
  for (const auto& v : vectors) {
    const double p = tillotson_pressure_raw(t, v.eta * t.rho0, v.u);
    if (v.p == 0.0) {
      EXPECT_NEAR(p, 0.0, 1e-6) << "eta " << v.eta << " u " << v.u;
    } else {
      EXPECT_LT(rel(p, v.p), 1e-4) << "eta " << v.eta << " u " << v.u << " P " << p;
    }
    // With a do-nothing policy, the state is the raw EOS.
    EXPECT_EQ(tillotson_state(t, no_policy(), v.eta * t.rho0, v.u).p, p);
  }
}

TEST(Tillotson, ExpandedVectorIsPureAlphaTermAtLowDensity) {
  // At eta = 0.1, alpha z^2 = 405: the bracket is ~1e-176 of a rho u; P = a rho u exactly in double.
  const TillotsonParams t = basalt();
  EXPECT_DOUBLE_EQ(tillotson_pressure_raw(t, 0.1 * t.rho0, 3e7), 0.5 * 270.0 * 3e7);
}

// ---- continuity ---------------------------------------------------------------------------------------

TEST(Tillotson, ContinuousAcrossReferenceDensity) {
  for (const char* name : {"basalt", "granite", "iron", "ice"}) {
    const TillotsonParams t = named(name).till;
    for (double u : {0.0, 0.5 * t.u_iv, 0.5 * (t.u_iv + t.u_cv), 2.0 * t.u_cv, 10.0 * t.u_cv}) {
      const double d = 1e-9;
      const double above = tillotson_pressure_raw(t, t.rho0 * (1 + d), u);
      const double below = tillotson_pressure_raw(t, t.rho0 * (1 - d), u);
      // Smooth: the change is ~ 2 d rho0 dP/drho ~ 2 d (A + rho0 u); a jump would be ~ GPa.
      EXPECT_LT(std::fabs(above - below), 10.0 * d * (t.A + t.rho0 * u)) << name << " u " << u;
    }
  }
}

TEST(Tillotson, BlendContinuousAtIncipientAndCompleteVaporisation) {
  for (const char* name : {"basalt", "granite", "iron", "ice"}) {
    const TillotsonParams t = named(name).till;
    for (double eta : {0.3, 0.5, 0.8, 0.95}) {
      const double rho = eta * t.rho0;
      for (double ub : {t.u_iv, t.u_cv}) {
        const double du = 1e-6 * ub;
        const double lo = tillotson_pressure_raw(t, rho, ub - du);
        const double hi = tillotson_pressure_raw(t, rho, ub + du);
        double dr_lo = 0, du_lo = 0, dr_hi = 0, du_hi = 0;
        tillotson_derivatives_raw(t, rho, ub - du, dr_lo, du_lo);
        tillotson_derivatives_raw(t, rho, ub + du, dr_hi, du_hi);
        // A continuous P moves by ~ du (|dP/du|_below + |dP/du|_above); a missing or swapped blend
        // jumps by |P_e - P_c| ~ GPa.
        EXPECT_LT(std::fabs(hi - lo), 2.0 * du * (std::fabs(du_lo) + std::fabs(du_hi)) + 1e-9 * t.A)
            << name << " eta " << eta << " u " << ub;
      }
    }
  }
}

// ---- derivatives and c^2 against centred differences --------------------------------------------------

struct Point {
  const char* material;
  double eta, u;
  const char* region;
};

const std::vector<Point>& derivative_points() {
  static const std::vector<Point> pts = {
      {"basalt", 1.5, 1e7, "compressed"},   {"basalt", 2.0, 1e8, "compressed hot"},
      {"basalt", 0.95, 2e6, "cold expanded"}, {"basalt", 0.9, 1e6, "cold expanded"},
      {"basalt", 0.5, 1e7, "blend"},          {"basalt", 0.8, 5e6, "blend"},
      {"basalt", 0.8, 1.5e7, "blend"},        {"basalt", 0.5, 3e7, "expanded"},
      {"basalt", 0.3, 2e7, "expanded"},       {"basalt", 0.7, 1e9, "expanded very hot"},
      {"granite", 0.6, 1e7, "blend"},         {"granite", 0.6, 3e7, "expanded"},
      {"iron", 1.3, 5e6, "compressed"},       {"iron", 0.7, 5e6, "blend"},
      {"iron", 0.7, 2e7, "expanded"},         {"ice", 0.6, 2e6, "blend"},
      {"ice", 0.8, 8e6, "expanded"},          {"ice", 1.4, 1e6, "compressed"},
  };
  return pts;
}

double fd_drho(const TillotsonParams& t, double rho, double u) {
  const double h = 1e-5 * rho;
  return (tillotson_pressure_raw(t, rho + h, u) - tillotson_pressure_raw(t, rho - h, u)) / (2 * h);
}
double fd_du(const TillotsonParams& t, double rho, double u) {
  const double h = 1e-5 * u;
  return (tillotson_pressure_raw(t, rho, u + h) - tillotson_pressure_raw(t, rho, u - h)) / (2 * h);
}

TEST(Tillotson, DerivativesMatchCentredDifferencesInEveryRegion) {
  for (const auto& pt : derivative_points()) {
    const TillotsonParams t = named(pt.material).till;
    const double rho = pt.eta * t.rho0;
    double dpdr = 0, dpdu = 0;
    tillotson_derivatives_raw(t, rho, pt.u, dpdr, dpdu);
    EXPECT_LT(rel(dpdr, fd_drho(t, rho, pt.u)), 1e-6) << pt.material << " " << pt.region << " eta " << pt.eta;
    EXPECT_LT(rel(dpdu, fd_du(t, rho, pt.u)), 1e-6) << pt.material << " " << pt.region << " eta " << pt.eta;
  }
}

TEST(Tillotson, SoundSpeedMatchesCentredDifferencesInEveryRegion) {
  for (const auto& pt : derivative_points()) {
    const TillotsonParams t = named(pt.material).till;
    const double rho = pt.eta * t.rho0;
    const double p = tillotson_pressure_raw(t, rho, pt.u);
    const double c2_fd = fd_drho(t, rho, pt.u) + p / (rho * rho) * fd_du(t, rho, pt.u);
    EXPECT_LT(rel(tillotson_c2_raw(t, rho, pt.u), c2_fd), 1e-6)
        << pt.material << " " << pt.region << " eta " << pt.eta << " u " << pt.u;
  }
}

TEST(Tillotson, BlendSoundSpeedIncludesTheWeightDerivative) {
  // At eta = 0.5, u = 10 MJ/kg the (P_e - P_c)/(u_cv - u_iv) term of the blend (docs/physics.md section 8,
  // Tillotson EOS, "In the blend") matters. Value from an independent centred-difference evaluation of
  // the raw EOS: c^2 = 2.20499e7 m^2/s^2.
  const TillotsonParams t = basalt();
  const double rho = 0.5 * t.rho0, u = 1e7;
  EXPECT_LT(rel(tillotson_c2_raw(t, rho, u), 2.20499e7), 1e-5);
  double dpdr = 0, dpdu = 0;
  tillotson_derivatives_raw(t, rho, u, dpdr, dpdu);
  // Without the weight-derivative term dP/du would be w dPe/du + (1-w) dPc/du ~ 1.7e3 kg/m^3.
  EXPECT_LT(rel(dpdu, 847.773), 1e-5);
}

TEST(Tillotson, ColdCompressedClosedForm) {
  // u = 0 (omega = 1): P = A mu + B mu^2, dP/drho = (A + 2 B mu)/rho0, dP/du = rho (a + b).
  const TillotsonParams t = basalt();
  const double mu = 0.2, rho = 1.2 * t.rho0;
  const double p = t.A * mu + t.B * mu * mu;
  const double c2 = (t.A + 2 * t.B * mu) / t.rho0 + p / (rho * rho) * rho * (t.a + t.b);
  EXPECT_LT(rel(tillotson_c2_raw(t, rho, 0.0), c2), 1e-14);
  EXPECT_DOUBLE_EQ(tillotson_c2_raw(t, t.rho0, 0.0), t.A / t.rho0);  // P = 0 at the reference state
}

// ---- tension policy ------------------------------------------------------------------------------------

TEST(TensionPolicy, PressureFloorRaisesTension) {
  const TillotsonParams t = basalt();
  const double rho = 0.9 * t.rho0;
  ASSERT_LT(tillotson_pressure_raw(t, rho, 0.0), -2e9);  // raw tension -2.403 GPa
  const TensionPolicy def = named("basalt").policy;      // p_floor = 0
  EXPECT_EQ(tillotson_state(t, def, rho, 0.0).p, 0.0);
  TensionPolicy keep = def;
  keep.p_floor = -kInf;
  EXPECT_LT(rel(tillotson_state(t, keep, rho, 0.0).p, -2.403e9), 1e-4);
  TensionPolicy pos = def;
  pos.p_floor = 1e5;  // also raises a zero pressure
  EXPECT_EQ(tillotson_state(t, pos, t.rho0, 0.0).p, 1e5);
  // Above the floor nothing changes.
  EXPECT_EQ(tillotson_state(t, pos, 1.2 * t.rho0, 0.0).p, tillotson_pressure_raw(t, 1.2 * t.rho0, 0.0));
}

TEST(TensionPolicy, ColdExpansionCutDropsColdTerms) {
  const TillotsonParams t = basalt();
  TensionPolicy cut = no_policy();
  cut.eta_cut = 0.9;
  const double rho = 0.85 * t.rho0, u = 1e5;  // cold branch, below the cut
  const double eta = 0.85;
  const double omega = u / (t.u0 * eta * eta) + 1.0;
  const double thermal = (t.a + t.b / omega) * rho * u;  // P_c without A mu + B mu^2
  ASSERT_LT(tillotson_pressure_raw(t, rho, u), 0.0);      // uncut: tension
  EXPECT_LT(rel(tillotson_state(t, cut, rho, u).p, thermal), 1e-14);
  // Above the cut: untouched.
  EXPECT_EQ(tillotson_state(t, cut, 0.95 * t.rho0, u).p, tillotson_pressure_raw(t, 0.95 * t.rho0, u));
  // eta_cut = 0 disables it.
  EXPECT_EQ(tillotson_state(t, no_policy(), rho, u).p, tillotson_pressure_raw(t, rho, u));
}

TEST(TensionPolicy, CutIsConsistentInDerivativesAndBlend) {
  const TillotsonParams t = basalt();
  TensionPolicy cut = no_policy();
  cut.eta_cut = 0.9;
  const auto p_cut = [&](double rho, double u) { return tillotson_state(t, cut, rho, u).p; };
  for (double u : {1e6, 1e7}) {  // cold branch and blend, both below the cut
    const double rho = 0.85 * t.rho0;
    const double hr = 1e-5 * rho, hu = 1e-5 * u;
    const double dpdr = (p_cut(rho + hr, u) - p_cut(rho - hr, u)) / (2 * hr);
    const double dpdu = (p_cut(rho, u + hu) - p_cut(rho, u - hu)) / (2 * hu);
    const double c2_fd = dpdr + p_cut(rho, u) / (rho * rho) * dpdu;
    EXPECT_LT(rel(tillotson_state(t, cut, rho, u).c2, c2_fd), 1e-6) << "u " << u;
    EXPECT_NE(tillotson_state(t, cut, rho, u).c2, tillotson_c2_raw(t, rho, u)) << "u " << u;
  }
  // In the blend the cut acts on the P_c part: P stays continuous in u at u_iv.
  const double rho = 0.85 * t.rho0, du = 1.0;
  EXPECT_LT(std::fabs(p_cut(rho, t.u_iv + du) - p_cut(rho, t.u_iv - du)), 1e5);
  EXPECT_GT(std::fabs(p_cut(rho, 1e7) - tillotson_pressure_raw(t, rho, 1e7)), 1e8);
}

TEST(TensionPolicy, SoundSpeedFloor) {
  const TillotsonParams t = basalt();
  const double rho = 0.4 * t.rho0;  // u = 0: c^2 = (A/rho0)(1 + 4 mu) < 0 here
  ASSERT_LT(tillotson_c2_raw(t, rho, 0.0), 0.0);
  const TensionPolicy def = named("basalt").policy;
  EXPECT_DOUBLE_EQ(tillotson_state(t, def, rho, 0.0).c2, 0.01 * t.A / t.rho0);
  TensionPolicy half = def;
  half.c2_floor_fraction = 0.5;
  // u = 0, A = B: P = A mu eta, so c^2 = (A + 2 B mu)/rho0 + (P/rho)(a + b) = (A/rho0)(1 + 4 mu).
  // At eta = 0.85 that is 0.4 A/rho0: above the default floor and below 0.5 A/rho0.
  const double rho7 = 0.85 * t.rho0;
  EXPECT_NEAR(tillotson_c2_raw(t, rho7, 0.0), 0.4 * t.A / t.rho0, 1e-9 * t.A / t.rho0);
  EXPECT_EQ(tillotson_state(t, def, rho7, 0.0).c2, tillotson_c2_raw(t, rho7, 0.0));
  EXPECT_DOUBLE_EQ(tillotson_state(t, half, rho7, 0.0).c2, 0.5 * t.A / t.rho0);
  // Fraction 0 still returns c^2 > 0.
  const State s = tillotson_state(t, no_policy(), rho, 0.0);
  EXPECT_GT(s.c2, 0.0);
  EXPECT_EQ(s.c2, kC2Min);
  // Above the floor, c^2 is the exact one.
  EXPECT_EQ(tillotson_state(t, def, 1.5 * t.rho0, 1e7).c2, tillotson_c2_raw(t, 1.5 * t.rho0, 1e7));
}

TEST(Tillotson, NeverNaNOverAWideRange) {
  std::vector<double> etas = {0.0};
  for (double e = 1e-300; e < 1e6; e *= 3.7) etas.push_back(e);
  std::vector<double> us = {-1e7, -1.0, 0.0};
  for (double u = 1e-3; u < 1e14; u *= 5.3) us.push_back(u);
  for (const std::string& name : material_names()) {
    const Material m = named(name);
    const TillotsonParams& t = m.till;
    TensionPolicy cut = m.policy;
    cut.eta_cut = 0.9;
    for (double eta : etas) {
      for (double u : us) {
        const double rho = eta * t.rho0;
        const double p = tillotson_pressure_raw(t, rho, u);
        double dr = 0, du = 0;
        tillotson_derivatives_raw(t, rho, u, dr, du);
        const double c2 = tillotson_c2_raw(t, rho, u);
        const State s = evaluate(m, rho, u);
        const State sc = tillotson_state(t, cut, rho, u);
        ASSERT_TRUE(std::isfinite(p) && std::isfinite(dr) && std::isfinite(du) && std::isfinite(c2))
            << name << " eta " << eta << " u " << u;
        ASSERT_TRUE(std::isfinite(s.p) && std::isfinite(s.c2) && s.c2 > 0 && s.p >= 0.0)
            << name << " eta " << eta << " u " << u;
        ASSERT_TRUE(std::isfinite(sc.p) && std::isfinite(sc.c2) && sc.c2 > 0) << name << " eta " << eta;
      }
    }
  }
}

TEST(Tillotson, NegativeEnergyIsZeroEnergy) {
  const TillotsonParams t = basalt();
  for (double eta : {0.5, 0.9, 1.0, 1.3}) {
    EXPECT_EQ(tillotson_pressure_raw(t, eta * t.rho0, -5e5), tillotson_pressure_raw(t, eta * t.rho0, 0.0));
    EXPECT_EQ(tillotson_c2_raw(t, eta * t.rho0, -5e5), tillotson_c2_raw(t, eta * t.rho0, 0.0));
  }
}

// ---- effective gamma ------------------------------------------------------------------------------------

TEST(EffectiveGamma, IdealGasGivesItsGamma) {
  for (double g : {1.1, 1.4, 5.0 / 3.0, 3.0}) {
    const IdealGas gas{g};
    const State s = ideal_state(gas, 0.7, 3.2);
    EXPECT_NEAR(effective_gamma(0.7, s.p, s.c2), g, 1e-14) << g;
  }
}

TEST(EffectiveGamma, GuardedAtZeroAndNegativePressure) {
  EXPECT_EQ(effective_gamma(2700.0, 0.0, 1e7), 5.0 / 3.0);
  EXPECT_EQ(effective_gamma(2700.0, -2.4e9, 1e7), 5.0 / 3.0);
  EXPECT_EQ(effective_gamma(2700.0, -2.4e9, 1e7, 2.5), 2.5);
  EXPECT_EQ(effective_gamma(2700.0, 1e-3, 1e7, 2.5), 2.5);  // P <= 1e-12 rho c2: near vacuum of stiffness
  EXPECT_EQ(effective_gamma(2700.0, std::numeric_limits<double>::quiet_NaN(), 1e7, 2.5), 2.5);
  // Clamps.
  EXPECT_EQ(effective_gamma(2700.0, 1e5, 1e7), kGammaMax);  // rho c2/P = 2.7e5
  EXPECT_EQ(effective_gamma(1.0, 1.0, 0.5), kGammaMin);     // 0.5 < 1
  EXPECT_EQ(effective_gamma(1.0, 1.0, -1.0), kGammaMin);    // c2 < 0
  EXPECT_EQ(effective_gamma(1.0, 0.0, 1.0, std::numeric_limits<double>::quiet_NaN()), kGammaMin);
  EXPECT_EQ(effective_gamma(1.0, 0.0, 1.0, 0.5), kGammaMin);
}

TEST(EffectiveGamma, TillotsonHotExpandedIsNearOnePlusA) {
  // Far into the expanded branch P -> a rho u and c^2 -> a u (1 + a): gamma -> 1 + a.
  const Material m = named("basalt");
  const double rho = 0.05 * m.till.rho0, u = 1e9;
  const State s = evaluate(m, rho, u);
  EXPECT_NEAR(effective_gamma(rho, s.p, s.c2), 1.5, 1e-6);
}

// ---- materials ------------------------------------------------------------------------------------------

TEST(Materials, NamedParameterSets) {
  const Material b = named("basalt");
  EXPECT_EQ(b.name, "basalt");
  EXPECT_EQ(b.kind, Kind::kTillotson);
  EXPECT_EQ(b.till.rho0, 2700.0);
  EXPECT_EQ(b.till.A, 26.7e9);
  EXPECT_EQ(b.till.B, 26.7e9);
  EXPECT_EQ(b.till.a, 0.5);
  EXPECT_EQ(b.till.b, 1.5);
  EXPECT_EQ(b.till.alpha, 5.0);
  EXPECT_EQ(b.till.beta, 5.0);
  EXPECT_EQ(b.till.u0, 487e6);
  EXPECT_EQ(b.till.u_iv, 4.72e6);
  EXPECT_EQ(b.till.u_cv, 18.2e6);
  EXPECT_NEAR(std::sqrt(b.till.A / b.till.rho0), 3145.0, 0.5);  // basalt's bulk sound speed, m/s

  const Material g = named("granite");
  EXPECT_EQ(g.till.rho0, 2680.0);
  EXPECT_EQ(g.till.A, 18e9);
  EXPECT_EQ(g.till.B, 18e9);
  EXPECT_EQ(g.till.b, 1.3);
  EXPECT_EQ(g.till.u0, 16e6);
  EXPECT_EQ(g.till.u_iv, 3.5e6);
  EXPECT_EQ(g.till.u_cv, 18e6);

  const Material fe = named("iron");
  EXPECT_EQ(fe.till.rho0, 7800.0);
  EXPECT_EQ(fe.till.A, 128e9);
  EXPECT_EQ(fe.till.B, 105e9);
  EXPECT_EQ(fe.till.u0, 9.5e6);
  EXPECT_EQ(fe.till.u_iv, 2.4e6);
  EXPECT_EQ(fe.till.u_cv, 8.67e6);

  const Material ice = named("ice");
  EXPECT_EQ(ice.till.rho0, 917.0);
  EXPECT_EQ(ice.till.A, 9.47e9);
  EXPECT_EQ(ice.till.a, 0.3);
  EXPECT_EQ(ice.till.b, 0.1);
  EXPECT_EQ(ice.till.alpha, 10.0);
  EXPECT_EQ(ice.till.beta, 5.0);
  EXPECT_EQ(ice.till.u0, 10e6);
  EXPECT_EQ(ice.till.u_iv, 0.773e6);
  EXPECT_EQ(ice.till.u_cv, 3.04e6);

  for (const Material* m : {&b, &g, &fe, &ice}) {
    EXPECT_EQ(m->policy.p_floor, 0.0) << m->name;
    EXPECT_EQ(m->policy.eta_cut, 0.0) << m->name;
    EXPECT_EQ(m->policy.c2_floor_fraction, 0.01) << m->name;
  }
}

TEST(Materials, NamesAndUnknown) {
  const std::vector<std::string> names = material_names();
  EXPECT_EQ(names, (std::vector<std::string>{"basalt", "granite", "iron", "ice"}));
  Material m;
  m.name = "unchanged";
  EXPECT_FALSE(named_material("unobtainium", m));
  EXPECT_FALSE(named_material("ideal_gas", m));
  EXPECT_FALSE(named_material("Basalt", m));
  EXPECT_FALSE(named_material("", m));
  EXPECT_EQ(m.name, "unchanged");
}

TEST(Materials, TableReturnsIndices) {
  MaterialTable table;
  Material gas;
  gas.name = "ideal_gas";
  gas.ideal.gamma = 5.0 / 3.0;
  EXPECT_EQ(table.add(named("basalt")), 0);
  EXPECT_EQ(table.add(gas), 1);
  EXPECT_EQ(table.add(named("iron")), 2);
  EXPECT_EQ(table.size(), 3u);
  EXPECT_EQ(table[0].name, "basalt");
  EXPECT_EQ(table[1].kind, Kind::kIdealGas);
  EXPECT_EQ(table[2].till.A, 128e9);
  EXPECT_DOUBLE_EQ(evaluate(table[1], 1.0, 1.5).p, 1.0);
}

}  // namespace
}  // namespace qdstar::eos
