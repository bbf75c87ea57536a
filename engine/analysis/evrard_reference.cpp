// qdstar engine: the 1D Lagrangian reference of the Evrard collapse (scheme in evrard_reference.hpp).
#include "analysis/evrard_reference.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/error.hpp"

namespace qdstar::analysis {

double EvrardProfile::at(const std::vector<double>& f, double x) const {
  if (r.empty() || f.size() != r.size()) return 0;
  if (x <= r.front()) return f.front();
  if (x >= r.back()) return f.back();
  const auto it = std::upper_bound(r.begin(), r.end(), x);
  const std::size_t k = static_cast<std::size_t>(it - r.begin());
  const double w = (x - r[k - 1]) / (r[k] - r[k - 1]);
  return (1 - w) * f[k - 1] + w * f[k];
}

namespace {

constexpr double kGamma = 5.0 / 3.0, kG = 1.0, kC2 = 2.0, kC1 = 0.3;
constexpr double k4pi = 4 * std::numbers::pi;

struct Shells {
  int n = 0;
  double dm = 0;                        ///< shell mass
  std::vector<double> r, v, a, m_in;    ///< interfaces 0..n: radius, velocity, acceleration, mass inside
  std::vector<double> dm_node;          ///< interface mass (half of each adjacent shell)
  std::vector<double> vol, rho, u, p, q;  ///< shells 0..n-1

  void volumes() {
    for (int i = 0; i < n; ++i) {
      vol[i] = k4pi / 3 * (r[i + 1] * r[i + 1] * r[i + 1] - r[i] * r[i] * r[i]);
      rho[i] = dm / vol[i];
    }
  }
  void accelerations() {
    a[0] = 0;
    for (int j = 1; j <= n; ++j) {
      const double out = j < n ? p[j] + q[j] : 0.0, in = p[j - 1] + q[j - 1];
      a[j] = -k4pi * r[j] * r[j] * (out - in) / dm_node[j] - kG * m_in[j] / (r[j] * r[j]);
    }
  }
  EvrardEnergy energy(double t) const {
    EvrardEnergy e;
    e.t = t;
    for (int j = 1; j <= n; ++j) {
      e.kinetic += 0.5 * dm_node[j] * v[j] * v[j];
      e.potential -= kG * m_in[j] * dm_node[j] / r[j];
    }
    for (int i = 0; i < n; ++i) e.thermal += dm * u[i];
    return e;
  }
  EvrardProfile profile(double t) const {
    EvrardProfile pr;
    pr.t = t;
    for (int i = 0; i < n; ++i) {
      pr.r.push_back(0.5 * (r[i] + r[i + 1]));
      pr.v.push_back(0.5 * (v[i] + v[i + 1]));
      pr.rho.push_back(rho[i]);
      pr.p.push_back(p[i]);
      pr.u.push_back(u[i]);
    }
    return pr;
  }
  double time_step() const {
    double dt = 1e300;
    for (int i = 0; i < n; ++i) {
      const double c = std::sqrt(kGamma * p[i] / rho[i]), dv = std::abs(v[i + 1] - v[i]);
      dt = std::min(dt, 0.2 * (r[i + 1] - r[i]) / (c + 2 * dv + 1e-300));
    }
    for (int j = 1; j <= n; ++j) dt = std::min(dt, 0.05 * std::sqrt(r[j] / (std::abs(a[j]) + 1e-300)));
    return dt;
  }
};

}  // namespace

EvrardReference evrard_reference(int shells, const std::vector<double>& profile_times, double t_end, double sample_dt) {
  if (shells < 50 || shells > 100000) throw InvalidInput("shells", "must lie in [50, 100000], got " + std::to_string(shells));
  if (!(sample_dt > 0) || !std::isfinite(sample_dt)) throw InvalidInput("sample_dt", "must be a finite number > 0");
  if (!std::isfinite(t_end)) throw InvalidInput("t_end", "must be finite");
  std::vector<double> times = profile_times;
  for (double t : times)
    if (!(t >= 0) || !std::isfinite(t)) throw InvalidInput("profile_times", "must be finite and >= 0");
  std::sort(times.begin(), times.end());
  const double t_stop = std::max(t_end, times.empty() ? 0.0 : times.back());

  Shells s;
  s.n = shells;
  s.dm = 1.0 / shells;
  s.r.resize(shells + 1);
  s.v.assign(shells + 1, 0.0);
  s.a.assign(shells + 1, 0.0);
  s.m_in.resize(shells + 1);
  s.dm_node.resize(shells + 1);
  s.vol.resize(shells);
  s.rho.resize(shells);
  s.u.assign(shells, 0.05);
  s.p.resize(shells);
  s.q.assign(shells, 0.0);
  for (int j = 0; j <= shells; ++j) {
    s.m_in[j] = static_cast<double>(j) / shells;
    s.r[j] = std::sqrt(s.m_in[j]);  // M(r) = r^2
    s.dm_node[j] = j == 0 ? 0.5 * s.dm : j == shells ? 0.5 * s.dm : s.dm;
  }
  s.volumes();
  for (int i = 0; i < shells; ++i) s.p[i] = (kGamma - 1) * s.rho[i] * s.u[i];
  s.accelerations();

  EvrardReference out;
  double t = 0, next_sample = 0;
  const double e0 = s.energy(0).total();
  std::size_t next_profile = 0;
  std::vector<double> r1(shells + 1), v1(shells + 1), u1(shells), p1(shells), pq(shells);
  for (;;) {
    const EvrardEnergy e = s.energy(t);
    if (t >= next_sample * (1 - 1e-12)) {
      out.energy.push_back(e);
      next_sample += sample_dt;
    }
    while (next_profile < times.size() && t >= times[next_profile] * (1 - 1e-12)) out.profiles.push_back(s.profile(t)), ++next_profile;
    out.energy_relative_error = std::max(out.energy_relative_error, std::abs(e.total() - e0) / std::abs(e0));
    if (t >= t_stop * (1 - 1e-12)) break;
    double dt = std::min({s.time_step(), t_stop - t, next_sample - t});
    if (next_profile < times.size()) dt = std::min(dt, times[next_profile] - t);
    if (!(dt > 0)) throw NumericalFailure("Evrard reference: time step " + std::to_string(dt) + " at t = " + std::to_string(t));
    // Implicit midpoint step, solved by fixed-point iteration: with the areas
    // A_j = 4 pi (r^2 + r r' + r'^2)/3 (so that sum A dr is exactly the volume change), gravity
    // G M_j/(r r') (exactly the change of -G M dm/r) and one time-centred P + q for both equations,
    // the step conserves total energy up to the iteration's residual.
    for (int j = 0; j <= shells; ++j) { r1[j] = s.r[j] + dt * s.v[j]; v1[j] = s.v[j]; }
    for (int i = 0; i < shells; ++i) { u1[i] = s.u[i]; p1[i] = s.p[i]; }
    for (int it = 0; it < 6; ++it) {
      for (int i = 0; i < shells; ++i) {
        const double vol1 = k4pi / 3 * (r1[i + 1] * r1[i + 1] * r1[i + 1] - r1[i] * r1[i] * r1[i]);
        const double rho_mid = 2 * s.dm / (s.vol[i] + vol1);
        const double dv = 0.5 * (s.v[i + 1] + v1[i + 1] - s.v[i] - v1[i]);
        const double c = std::sqrt(kGamma * 0.5 * (s.p[i] + p1[i]) / rho_mid);
        s.q[i] = dv < 0 ? rho_mid * (kC2 * dv * dv - kC1 * c * dv) : 0.0;
        pq[i] = 0.5 * (s.p[i] + p1[i]) + s.q[i];
      }
      for (int j = 1; j <= shells; ++j) {
        const double A = k4pi / 3 * (s.r[j] * s.r[j] + s.r[j] * r1[j] + r1[j] * r1[j]);
        const double p_out = j < shells ? pq[j] : 0.0;
        const double F = -A * (p_out - pq[j - 1]) - s.dm_node[j] * kG * s.m_in[j] / (s.r[j] * r1[j]);
        v1[j] = s.v[j] + dt * F / s.dm_node[j];
        r1[j] = s.r[j] + 0.5 * dt * (s.v[j] + v1[j]);
      }
      for (int i = 0; i < shells; ++i) {
        if (!(r1[i + 1] > r1[i])) throw NumericalFailure("Evrard reference: shells crossed at t = " + std::to_string(t));
        const double vol1 = k4pi / 3 * (r1[i + 1] * r1[i + 1] * r1[i + 1] - r1[i] * r1[i] * r1[i]);
        u1[i] = s.u[i] - pq[i] * (vol1 - s.vol[i]) / s.dm;
        if (!(u1[i] > 0)) throw NumericalFailure("Evrard reference: u <= 0 in shell " + std::to_string(i));
        p1[i] = (kGamma - 1) * s.dm / vol1 * u1[i];
      }
    }
    s.r = r1;
    s.v = v1;
    s.u = u1;
    s.p = p1;
    s.volumes();
    s.accelerations();
    t += dt;
  }
  return out;
}

}  // namespace qdstar::analysis
