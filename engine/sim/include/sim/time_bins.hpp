// qdstar engine: individual time steps in power-of-two bins (docs/physics.md section 6b, individual
// time steps). Particle i's step is 2^bin_i ticks; its rates (a, du/dt, vsig) are recomputed at the
// ticks that are multiples of 2^bin_i ("active"). Every substep advances every particle with the rates
// of its last refresh (x += h (v + a h/2), v += h a, u += h du/dt, which over a whole step is the
// global scheme's update), so all particles are always at the same time t and a step can be cut
// short at any tick (wake-up) without a correction.
//   - a cycle begins where every particle is due: each particle's own step (Courant with the signal
//     speed, force criterion) at most twice its last; the tick is the smallest; bins up to max_bin
//     and no step past the caller's dt_max;
//   - inside a cycle an active particle may move down any number of bins, or up one where the tick
//     is a multiple of the larger step; a particle that needs less than a tick halves the tick for
//     all;
//   - limiter (Saitoh & Makino 2009): no particle's bin more than 2 above (4x the step of) a
//     neighbour's within reach; an inactive particle that a shorter neighbour puts above that is woken
//     (its step cut at this tick; Durier & Dalla Vecchia 2012), and its next step ends at the next
//     tick of its new bin.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/step_set.hpp"

namespace qdstar::sim {

/// The bins of a run with individual time steps. Saved in checkpoints (the named members of visit).
struct TimeBins {
  int max_bin = 0;           ///< deepest bin at a cycle's start: steps up to 2^max_bin ticks; 0: one global step
  bool limiter = true;       ///< neighbour limiter and wake-up (off only to show what goes wrong without)
  double tick = 0;           ///< the shortest step of the cycle, s
  std::int64_t now = 0;      ///< ticks since the cycle began
  std::int64_t cycle = 0;    ///< the cycle's length, ticks (2^deepest bin); 0: a new cycle is due
  std::int64_t updates = 0;  ///< particle rate updates so far (moving particles)
  std::int64_t wakes = 0;    ///< particles woken by the limiter so far
  std::vector<double> bin;   ///< each particle's bin (whole numbers; double for the checkpoint arrays)
  // Per step, not saved (planned again from the state):
  std::vector<std::uint8_t> active;  ///< 1: rates recomputed this substep
  std::vector<std::uint8_t> fresh;   ///< 1: density, h and gradients recomputed this substep
  std::vector<double> dt;            ///< each particle's step, s
  std::size_t n_active = 0;          ///< moving particles active this substep

  template <class S, class V>
  static void visit(S& s, V&& v) {
    v("tick", s.tick); v("now", s.now); v("cycle", s.cycle); v("updates", s.updates); v("wakes", s.wakes);
    v("bin", s.bin);
  }
  static std::int64_t span(double b) { return std::int64_t{1} << static_cast<int>(b); }
  /// Ticks from now to particle i's next tick: its whole bin where its step starts now, less where it
  /// was woken between its bin's ticks (a partial step).
  std::int64_t due_in(std::size_t i) const { return span(bin[i]) - now % span(bin[i]); }
  /// Particle i's step from now, s.
  double step(std::size_t i) const { return tick * static_cast<double>(due_in(i)); }
  sph::StepSet set(bool gather) const { return sph::StepSet{active.data(), dt.data(), gather}; }
};

/// The shortest of the own steps: its particle, and whether the Courant condition set it.
struct OwnSteps {
  std::size_t particle = 0;
  bool cfl = true;
};

/// Particle i's two step criteria from its last rates (docs/physics.md section 6), s: Courant
/// C_cfl h/vsig and force C_f sqrt(h/|a|) (infinite where a = 0). One global step and the bins both
/// read them.
struct StepCriteria {
  double courant, force;
};
template <int D>
StepCriteria step_criteria(const Particles<D>& p, std::size_t i, double cfl, double force_factor) {
  double a2 = 0;
  for (int k = 0; k < D; ++k) a2 += p.a[k][i] * p.a[k][i];
  return {cfl * p.h[i] / p.vsig[i],
          a2 > 0 ? force_factor * std::sqrt(p.h[i] / std::sqrt(a2)) : std::numeric_limits<double>::infinity()};
}

/// Each moving particle's own step, the smaller criterion, s, into own (fixed particles: infinity).
template <int D>
OwnSteps own_steps(const Particles<D>& p, double cfl, double force_factor, std::vector<double>& own) {
  const std::size_t n = p.size();
  own.assign(n, std::numeric_limits<double>::infinity());
  OwnSteps out;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (p.fixed[i]) continue;
    const StepCriteria c = step_criteria(p, i, cfl, force_factor);
    own[i] = std::min(c.courant, c.force);
    if (own[i] < best) {
      best = own[i];
      out = {i, c.courant <= c.force};
    }
  }
  return out;
}

/// i and j interact (force kernels, density and gradient supports): |x_i - x_j| <= support max(h_i, h_j).
/// A test on the state, not on list membership, so that a resumed run (lists rebuilt elsewhere) plans
/// the same bins.
template <int D>
bool within_reach(const Particles<D>& p, const Domain<D>& dom, std::size_t i, std::size_t j, double support) {
  const Vec<D> d = dom.separation(p.pos(i), p.pos(j));
  double r2 = 0;
  for (int k = 0; k < D; ++k) r2 += d[k] * d[k];
  const double reach = 1.0001 * support * std::max(p.h[i], p.h[j]);
  return r2 <= reach * reach;
}

namespace detail {

/// Halve the tick s times: every bin moves down s levels of time, up s in number.
inline void refine(TimeBins& b, int s) {
  if (s <= 0) return;
  b.tick = std::ldexp(b.tick, -s);
  b.now <<= s;
  b.cycle <<= s;
  for (double& v : b.bin) v += s;
}

/// The limiter to its fixed point from the particles in `work` (whose bins changed): bins only move
/// down, so the result does not depend on the order.
template <int D>
void limit(TimeBins& b, const Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
           double support, std::vector<std::size_t>& work) {
  // Which of them have a neighbour more than 2 bins away (read only, in parallel; violations are
  // few), then the fixed point from those, one by one.
  auto apart = [&](std::size_t i, std::size_t j) {
    return !(i == j || p.fixed[i] || p.fixed[j]) && std::abs(b.bin[i] - b.bin[j]) > 2 &&
           within_reach(p, dom, i, j, support);
  };
  std::vector<std::uint8_t> flag(work.size(), 0);
  const auto m = static_cast<std::ptrdiff_t>(work.size());
#pragma omp parallel for schedule(dynamic, 256)
  for (std::ptrdiff_t w = 0; w < m; ++w) {
    const std::size_t j = work[static_cast<std::size_t>(w)];
    for (std::size_t s = nl.begin(j); s < nl.end(j); ++s)
      if (apart(nl.index[s], j)) { flag[static_cast<std::size_t>(w)] = 1; break; }
  }
  std::size_t kept = 0;
  for (std::size_t w = 0; w < work.size(); ++w)
    if (flag[w]) work[kept++] = work[w];
  work.resize(kept);
  while (!work.empty()) {
    const std::size_t j = work.back();
    work.pop_back();
    for (std::size_t s = nl.begin(j); s < nl.end(j); ++s) {
      const std::size_t i = nl.index[s];
      if (i == j || p.fixed[i] || p.fixed[j]) continue;
      const double lo = std::min(b.bin[i], b.bin[j]);
      const std::size_t hi = b.bin[i] > b.bin[j] ? i : j;
      if (b.bin[hi] <= lo + 2 || !within_reach(p, dom, i, j, support)) continue;
      // Down to 2 above. A woken particle's step is cut here, and its next one ends at the next
      // tick of its new bin (a partial step: TimeBins::due_in).
      b.bin[hi] = lo + 2;
      if (!b.active[hi]) {
        b.active[hi] = 1;
        ++b.wakes;
      }
      work.push_back(hi);
      if (hi == j) break;  // j moved: its list is gone through again from the work list
    }
  }
}

}  // namespace detail

/// The substep in ticks, to the next tick where some moving particle is due; sets b.dt and b.n_active.
template <int D>
std::int64_t substep_ticks(TimeBins& b, const Particles<D>& p) {
  const std::size_t n = p.size();
  std::int64_t ticks = b.cycle - b.now;
  b.n_active = 0;
  b.dt.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    b.dt[i] = b.step(i);
    if (p.fixed[i]) continue;
    ticks = std::min(ticks, b.due_in(i));
    b.n_active += b.active[i];
  }
  return std::max<std::int64_t>(ticks, 1);
}

/// Plan the next substep: the bins, the active particles and their steps (b.active, b.dt); returns the
/// substep in ticks. own[i]: particle i's own step from its last rates, s (fixed particles: ignored;
/// they are active every substep, for the boundary work). dt_max: no step past it, s.
template <int D>
std::int64_t plan_bins(TimeBins& b, const Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                       double support, const std::vector<double>& own, double dt_max) {
  const std::size_t n = p.size();
  if (b.bin.size() != n) { b.bin.assign(n, 0.0); b.cycle = 0; }
  b.active.assign(n, 0);
  const bool first = b.cycle == 0;
  bool sync = first || b.now >= b.cycle || static_cast<double>(b.cycle - b.now) * b.tick > dt_max * (1 + 1e-12);
  // Own step, at most twice the last (the whole bin's; read before any bin changes here).
  auto want = [&](std::size_t i) {
    return first ? own[i] : std::min(own[i], 2.0 * b.tick * static_cast<double>(TimeBins::span(b.bin[i])));
  };
  std::vector<std::size_t> work;
  int s = 0;  // halvings of the tick that some active particle needs (inside a cycle)
  if (!sync) {
    for (std::size_t i = 0; i < n; ++i) {
      b.active[i] = p.fixed[i] || b.now % TimeBins::span(b.bin[i]) == 0 ? 1 : 0;
      if (!b.active[i] || p.fixed[i]) continue;
      const double w = want(i);
      if (w < b.tick) s = std::max(s, static_cast<int>(std::ceil(std::log2(b.tick / w))));
    }
    // Tick counts stay below 2^52 (checkpoints keep them in doubles, exact below 2^53): a cycle
    // whose tick has halved this often starts anew instead.
    if (std::log2(static_cast<double>(b.cycle)) + s > 52) sync = true;
  }
  if (sync) {
    // A new cycle: every particle is due (a cut-short cycle wakes every particle here).
    double tick = dt_max;
    for (std::size_t i = 0; i < n; ++i)
      if (!p.fixed[i]) tick = std::min(tick, want(i));
    const double top = std::floor(std::log2(dt_max / tick * (1 + 1e-12)));
    const double cap = std::clamp(top, 0.0, static_cast<double>(b.max_bin));
    std::vector<double> bins(n, cap);
    for (std::size_t i = 0; i < n; ++i)
      if (!p.fixed[i]) bins[i] = std::clamp(std::floor(std::log2(want(i) / tick)), 0.0, cap);
    b.bin = std::move(bins);
    b.tick = tick;
    b.now = 0;
    b.active.assign(n, 1);
    if (b.limiter)
      for (std::size_t i = 0; i < n; ++i) work.push_back(i);
  } else {
    detail::refine(b, s);
    const double depth = std::log2(static_cast<double>(b.cycle));
    for (std::size_t i = 0; i < n; ++i) {
      if (!b.active[i] || p.fixed[i]) continue;
      const double wanted = std::max(0.0, std::floor(std::log2(want(i) / b.tick)));
      const double old = b.bin[i];
      double nb = old;
      if (wanted < old) nb = wanted;
      else if (wanted > old && old + 1 <= depth && b.now % TimeBins::span(old + 1) == 0) nb = old + 1;
      b.bin[i] = nb;
      // Every active particle checks its neighbours: pairs come within reach as particles move.
      if (b.limiter) work.push_back(i);
    }
  }
  if (b.limiter) detail::limit(b, p, dom, nl, support, work);
  if (sync) {
    double deepest = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (!p.fixed[i]) deepest = std::max(deepest, b.bin[i]);
    b.cycle = TimeBins::span(deepest);
  }
  return substep_ticks(b, p);
}

/// The steps of the active particles `which` halved (their du/dt would drive u negative over the
/// step): one bin down each, the tick halved first where one is already in the shallowest; the
/// limiter then runs from them. Returns the new substep in ticks.
template <int D>
std::int64_t shorten(TimeBins& b, const std::vector<std::size_t>& which, const Particles<D>& p, const Domain<D>& dom,
                     const neighbors::NeighborList& nl, double support) {
  for (const std::size_t i : which)
    if (b.bin[i] == 0) { detail::refine(b, 1); break; }
  for (const std::size_t i : which) b.bin[i] -= 1;
  std::vector<std::size_t> work = which;
  if (b.limiter) detail::limit(b, p, dom, nl, support, work);
  return substep_ticks(b, p);
}

/// The particles whose density, h and gradients a substep needs: the active ones and every particle
/// within their reach (b.fresh).
template <int D>
void mark_fresh(TimeBins& b, const Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                double support) {
  const auto n = static_cast<std::ptrdiff_t>(p.size());
  b.fresh.assign(p.size(), 0);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (!b.active[i]) continue;
    std::atomic_ref<std::uint8_t>(b.fresh[i]).store(1, std::memory_order_relaxed);
    for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
      const std::size_t j = nl.index[s];
      std::atomic_ref<std::uint8_t> fj(b.fresh[j]);
      if (fj.load(std::memory_order_relaxed) == 0 && within_reach(p, dom, i, j, support))
        fj.store(1, std::memory_order_relaxed);
    }
  }
}

/// The physics line of a run's time steps: with individual steps, the particle-updates made against
/// N x steps at the smallest bin (what one global step would have cost).
inline std::string describe_steps(const TimeBins& b, std::int64_t steps, std::int64_t moving) {
  std::ostringstream os;
  if (b.max_bin == 0) {
    os << "time steps: one global step, " << steps << " steps";
    return os.str();
  }
  const double global = static_cast<double>(steps) * static_cast<double>(moving);
  os.precision(3);
  os << "time steps: individual, bins up to 2^" << b.max_bin << (b.limiter ? "" : " (no limiter)") << ": "
     << b.updates << " particle-updates against N x steps = " << moving << " x " << steps << " = " << global << " ("
     << (global > 0 ? static_cast<double>(b.updates) / global : 0.0) << "), " << b.wakes << " wake-ups";
  return os.str();
}

}  // namespace qdstar::sim
