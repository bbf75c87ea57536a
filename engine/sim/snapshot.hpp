// qdstar engine: copy a simulation's state out: a Snapshot (run.hpp), padded to 3 components, and the
// end-of-run numbers of a Result.
#pragma once
#include "sim/run.hpp"
#include "sim/simulation.hpp"

namespace qdstar::sim {

template <int D>
Snapshot make_snapshot(const Simulation<D>& s) {
  const auto& p = s.particles();
  Snapshot out;
  out.time = s.time();
  out.dimension = D;
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) n += p.fixed[i] ? 0 : 1;
  out.x.assign(3 * n, 0.0);
  out.v.assign(3 * n, 0.0);
  out.box.assign(3, 0.0);
  for (int k = 0; k < D; ++k) out.box[static_cast<std::size_t>(k)] = s.domain().box[k];
  for (std::size_t i = 0, o = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    for (int k = 0; k < D; ++k) {
      out.x[3 * o + static_cast<std::size_t>(k)] = p.x[k][i];
      out.v[3 * o + static_cast<std::size_t>(k)] = p.v[k][i];
    }
    out.m.push_back(p.m[i]);
    out.rho.push_back(p.rho[i]);
    out.p.push_back(p.p[i]);
    out.u.push_back(p.u[i]);
    out.h.push_back(p.h[i]);
    out.id.push_back(p.id[i]);
    out.material.push_back(p.mat[i]);
    ++o;
  }
  return out;
}

/// Steps, time reached and energy error of a finished (or failed) run.
template <int D>
void record_end(Result& r, const Simulation<D>& s) {
  r.steps = s.steps();
  r.t_end = s.time();
  r.energy_relative_error = s.energy_relative_error();
}

}  // namespace qdstar::sim
