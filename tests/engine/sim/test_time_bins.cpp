// The bins of individual time steps (sim/time_bins.hpp; docs/physics.md section 6b) on a line of
// particles where one needs a step 2^10 shorter than the rest: the limiter's invariant (no bin more
// than 2 above a neighbour's within reach), the wake-up of inactive particles, the halving of the
// tick, the substep, and the output time.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "sim/time_bins.hpp"

namespace qdstar::sim {
namespace {

constexpr double kSupport = 3.54;  // the Gaussian GSPH force support, in h
constexpr std::size_t kN = 101, kHot = 50;

struct Line {
  Particles<1> p;
  Domain<1> dom;
  neighbors::NeighborList nl;
  std::vector<double> own = std::vector<double>(kN, 1.0);  // s
  Line() {
    for (std::size_t i = 0; i < kN; ++i) p.push(Vec<1>{static_cast<double>(i)}, Vec<1>{0.0}, 1.0, 1.0, 1.0, 1.2, 0);
    std::vector<std::vector<std::uint32_t>> lists(kN);
    for (std::size_t i = 0; i < kN; ++i)
      for (std::size_t j = 0; j < kN; ++j)
        if (i != j && std::abs(static_cast<double>(i) - static_cast<double>(j)) < 6.0)
          lists[i].push_back(static_cast<std::uint32_t>(j));
    nl.assign(lists);
    own[kHot] = 1.0 / 1024;
  }
  /// Pairs within reach whose bins lie more than 2 apart.
  int violations(const TimeBins& b) const {
    int v = 0;
    for (std::size_t i = 0; i < kN; ++i)
      for (std::size_t j = 0; j < kN; ++j)
        if (within_reach(p, dom, i, j, kSupport) && std::abs(b.bin[i] - b.bin[j]) > 2) ++v;
    return v;
  }
};

TEST(TimeBins, CycleStartBinsEveryParticleUnderTheLimiter) {
  Line l;
  TimeBins b;
  b.max_bin = 10;
  const std::int64_t ticks = plan_bins(b, l.p, l.dom, l.nl, kSupport, l.own, 10.0);
  EXPECT_EQ(b.tick, 1.0 / 1024);
  EXPECT_EQ(ticks, 1);
  EXPECT_EQ(b.bin[kHot], 0);
  EXPECT_EQ(l.violations(b), 0);
  // Reach is 3.54 h = 4.25 spacings: bins rise by 2 every 4 particles away from the hot one.
  EXPECT_EQ(b.bin[kHot + 4], 2);
  EXPECT_EQ(b.bin[kHot + 5], 4);
  EXPECT_EQ(b.bin[0], 10);
  EXPECT_EQ(b.cycle, 1024);
  EXPECT_EQ(b.n_active, kN);

  TimeBins off;
  off.max_bin = 10;
  off.limiter = false;
  plan_bins(off, l.p, l.dom, l.nl, kSupport, l.own, 10.0);
  EXPECT_EQ(off.bin[kHot + 1], 10) << "without the limiter the neighbour keeps its own step";
  EXPECT_GT(l.violations(off), 0);
}

TEST(TimeBins, ShorterStepHalvesTheTickAndWakesTheNeighbours) {
  Line l;
  TimeBins b;
  b.max_bin = 10;
  plan_bins(b, l.p, l.dom, l.nl, kSupport, l.own, 10.0);
  b.now += 1;  // one substep later: only the hot particle is due
  l.own[kHot] = 1.0 / 8192;  // it now needs a step 8 times shorter
  const std::int64_t ticks = plan_bins(b, l.p, l.dom, l.nl, kSupport, l.own, 10.0);
  EXPECT_EQ(b.tick, 1.0 / 8192);
  EXPECT_EQ(b.now, 8);
  EXPECT_EQ(b.cycle, 8192);
  EXPECT_EQ(b.bin[kHot], 0);
  EXPECT_EQ(ticks, 1);
  // Its neighbours sat in bin 2 + 3 = 5 (inactive at tick 8 of 32): woken, down to bin 2.
  EXPECT_EQ(b.active[kHot + 1], 1);
  EXPECT_EQ(b.bin[kHot + 1], 2);
  EXPECT_EQ(l.violations(b), 0);
  // Every bin moved 3 levels up, the hot one back down: each ring of 4 particles is woken, 2 bins
  // above the ring inside it, until a ring's bin fits: rings 1-6 on each side. A woken step is cut
  // here and the next one ends at its bin's next tick: ring 2 in bin 4 is due at tick 16, 8 ticks on.
  EXPECT_EQ(b.bin[kHot + 5], 4);
  EXPECT_EQ(b.dt[kHot + 5], 8 * b.tick);
  EXPECT_EQ(b.bin[kHot + 24], 12);
  EXPECT_EQ(b.active[kHot + 25], 0);
  EXPECT_EQ(b.bin[kHot + 25], 13);
  EXPECT_EQ(b.wakes, 48);
  EXPECT_EQ(b.active[0], 0);
  // Every step ends on a tick of its bin.
  for (std::size_t i = 0; i < kN; ++i)
    EXPECT_EQ((b.now + b.due_in(i)) % TimeBins::span(b.bin[i]), 0) << "particle " << i;
}

TEST(TimeBins, NoStepPastTheOutputTime) {
  Line l;
  TimeBins b;
  b.max_bin = 10;
  plan_bins(b, l.p, l.dom, l.nl, kSupport, l.own, 0.1);
  // The cycle ends at or before dt_max = 0.1 s: the deepest bin is floor(log2(0.1 * 1024)) = 6.
  EXPECT_EQ(b.bin[0], 6);
  EXPECT_LE(static_cast<double>(b.cycle) * b.tick, 0.1);
  // A caller that asks for less than the cycle has left starts a new cycle: every particle due.
  b.now = 3;
  const std::int64_t ticks = plan_bins(b, l.p, l.dom, l.nl, kSupport, l.own, 0.01);
  EXPECT_EQ(b.now, 0);
  EXPECT_EQ(b.n_active, kN);
  EXPECT_EQ(ticks, 1);
  EXPECT_LE(static_cast<double>(b.cycle) * b.tick, 0.01);
}

}  // namespace
}  // namespace qdstar::sim
