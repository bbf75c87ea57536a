// Unit tests of engine/eos/hugoniot: the Rankine-Hugoniot solver against the analytic ideal-gas
// jump and, for Tillotson materials, against the jump conditions themselves.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "eos/eos.hpp"
#include "eos/hugoniot.hpp"

namespace qdstar::eos {
namespace {

double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

Material ideal(double gamma) {
  Material m;
  m.name = "ideal_gas";
  m.kind = Kind::kIdealGas;
  m.ideal.gamma = gamma;
  return m;
}

Material named(const std::string& name) {
  Material m;
  EXPECT_TRUE(named_material(name, m)) << name;
  return m;
}

/// Relative residuals of the three jump conditions, with P recomputed from the EOS.
struct Residuals {
  double mass, momentum, energy;
};
Residuals residuals(const Material& m, double rho0, double u0, const HugoniotState& h) {
  const double p0 = evaluate(m, rho0, u0).p;
  const double p1 = evaluate(m, h.rho, h.u).p;
  const double us = h.shock_speed, up = h.particle_speed;
  Residuals r;
  r.mass = std::fabs(rho0 * us - h.rho * (us - up)) / (rho0 * us);
  r.momentum = std::fabs((p1 - p0) - rho0 * us * up) / (rho0 * us * up);
  r.energy = std::fabs((h.u - u0) - 0.5 * (p1 + p0) * (1.0 / rho0 - 1.0 / h.rho)) / (h.u - u0);
  return r;
}

// ---- ideal gas: analytic jump ----------------------------------------------------------------------

TEST(Hugoniot, IdealGasMatchesAnalyticJump) {
  for (double g : {1.4, 5.0 / 3.0}) {
    const Material m = ideal(g);
    const double rho0 = 1.0, p0 = 1.0, u0 = p0 / ((g - 1) * rho0);
    const double c0 = std::sqrt(g * p0 / rho0);
    for (double up : {1e-3, 0.1, 1.0, 10.0, 1e3}) {
      const HugoniotState h = tillotson_hugoniot(m, rho0, u0, up);
      // Us^2 - (g+1)/2 up Us - c0^2 = 0.
      const double k = 0.25 * (g + 1) * up;
      const double us = k + std::sqrt(k * k + c0 * c0);
      const double rho1 = rho0 * us / (us - up);
      const double p1 = p0 + rho0 * us * up;
      EXPECT_LT(rel(h.shock_speed, us), 1e-10) << "g " << g << " up " << up;
      EXPECT_LT(rel(h.rho, rho1), 1e-12) << "g " << g << " up " << up;
      EXPECT_LT(rel(h.p, p1), 1e-12) << "g " << g << " up " << up;
      EXPECT_EQ(h.particle_speed, up);
      // Equivalent Mach-number form: rho1/rho0 = (g+1) M^2/((g-1) M^2 + 2), P1/P0 = (2 g M^2 - (g-1))/(g+1).
      const double M2 = (h.shock_speed / c0) * (h.shock_speed / c0);
      EXPECT_LT(rel(h.rho / rho0, (g + 1) * M2 / ((g - 1) * M2 + 2)), 1e-10) << "g " << g << " up " << up;
      EXPECT_LT(rel(h.p / p0, (2 * g * M2 - (g - 1)) / (g + 1)), 1e-10) << "g " << g << " up " << up;
    }
  }
}

TEST(Hugoniot, IdealGasStrongShockLimit) {
  // Cold gas (P0 = 0): rho1/rho0 = (g+1)/(g-1), Us = (g+1)/2 up, u1 = up^2/2.
  for (double g : {1.4, 5.0 / 3.0, 1.1}) {
    const HugoniotState h = tillotson_hugoniot(ideal(g), 2.0, 0.0, 3.0);
    EXPECT_LT(rel(h.rho / 2.0, (g + 1) / (g - 1)), 1e-12) << g;
    EXPECT_LT(rel(h.shock_speed, 0.5 * (g + 1) * 3.0), 1e-12) << g;
    EXPECT_LT(rel(h.u, 4.5), 1e-12) << g;
    EXPECT_LT(rel(h.p, 2.0 * h.shock_speed * 3.0), 1e-12) << g;
  }
}

// ---- Tillotson --------------------------------------------------------------------------------------

TEST(Hugoniot, BasaltOneKmPerSecond) {
  const Material m = named("basalt");
  const double rho0 = m.till.rho0, c0 = std::sqrt(m.till.A / rho0);  // 3145 m/s
  const HugoniotState h = tillotson_hugoniot(m, rho0, 0.0, 1000.0);
  const Residuals r = residuals(m, rho0, 0.0, h);
  EXPECT_LT(r.mass, 1e-8);
  EXPECT_LT(r.momentum, 1e-8);
  EXPECT_LT(r.energy, 1e-8);
  EXPECT_GT(h.shock_speed, c0);
  EXPECT_LT(h.shock_speed, 2.0 * c0);
  // Independent bisection on the same jump conditions (Python, raw Tillotson): Us = 4683.89 m/s,
  // rho1/rho0 = 1.271452.
  EXPECT_LT(rel(h.shock_speed, 4683.887), 1e-5);
  EXPECT_LT(rel(h.rho / rho0, 1.2714524), 1e-6);
  EXPECT_LT(rel(h.u, 0.5e6), 1e-12);  // P0 = 0: u1 - u0 = up^2/2
  EXPECT_GT(h.rho, rho0);
  EXPECT_GT(h.p, 1e10);  // rho0 Us up = 12.6 GPa
}

TEST(Hugoniot, AcousticLimitIsTheSoundSpeed) {
  const Material m = named("basalt");
  const double rho0 = m.till.rho0;
  const double c0 = std::sqrt(evaluate(m, rho0, 0.0).c2);  // = sqrt(A/rho0) at P = 0
  const HugoniotState h = tillotson_hugoniot(m, rho0, 0.0, 1e-3);
  EXPECT_LT(rel(h.shock_speed, c0), 2e-6);  // Us = c0 + S up with S ~ 1.4
  EXPECT_GT(h.shock_speed, c0);
}

TEST(Hugoniot, JumpConditionsForAllMaterialsAndStrengths) {
  for (const std::string& name : material_names()) {
    const Material m = named(name);
    const double rho0 = m.till.rho0;
    double last_us = 0.0;
    for (double up : {10.0, 300.0, 1e3, 3e3, 1e4, 3e4}) {
      const HugoniotState h = tillotson_hugoniot(m, rho0, 0.0, up);
      const Residuals r = residuals(m, rho0, 0.0, h);
      EXPECT_LT(r.mass, 1e-8) << name << " up " << up;
      EXPECT_LT(r.momentum, 1e-8) << name << " up " << up;
      EXPECT_LT(r.energy, 1e-8) << name << " up " << up;
      EXPECT_GT(h.shock_speed, up) << name << " up " << up;
      EXPECT_GT(h.shock_speed, last_us) << name << " up " << up;  // Us rises with up
      EXPECT_GT(h.rho, rho0) << name;
      last_us = h.shock_speed;
    }
  }
}

TEST(Hugoniot, HotCompressedInitialState) {
  // Initial state off the reference: pre-compressed and hot, P0 = 1.00476e11 Pa (the basalt raw-EOS
  // test vector eta = 1.5, u = 10 MJ/kg of test_eos.cpp).
  const Material m = named("basalt");
  const double rho0 = 1.5 * m.till.rho0, u0 = 1e7;
  const HugoniotState h = tillotson_hugoniot(m, rho0, u0, 2000.0);
  const Residuals r = residuals(m, rho0, u0, h);
  EXPECT_LT(r.mass, 1e-8);
  EXPECT_LT(r.momentum, 1e-8);
  EXPECT_LT(r.energy, 1e-8);
  EXPECT_GT(h.shock_speed, std::sqrt(evaluate(m, rho0, u0).c2));  // supersonic w.r.t. the initial state
}

TEST(Hugoniot, RejectsInvalidInput) {
  const Material m = named("basalt");
  EXPECT_THROW(tillotson_hugoniot(m, 2700.0, 0.0, 0.0), InvalidInput);
  EXPECT_THROW(tillotson_hugoniot(m, 2700.0, 0.0, -5.0), InvalidInput);
  EXPECT_THROW(tillotson_hugoniot(m, 2700.0, 0.0, std::numeric_limits<double>::quiet_NaN()), InvalidInput);
  EXPECT_THROW(tillotson_hugoniot(m, 0.0, 0.0, 1000.0), InvalidInput);
  EXPECT_THROW(tillotson_hugoniot(m, 2700.0, -1.0, 1000.0), InvalidInput);
}

}  // namespace
}  // namespace qdstar::eos
