// Gravity benchmark: tree cost per particle and force error against the direct sum (on a random
// subsample of targets), for a uniform ball or a Plummer sphere. Prints one JSON line.
//   qdstar_bench_gravity N [uniform|plummer] [theta] [alpha] [leaf_size] [group_size]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <ctime>

#include "gravity/gravity.hpp"

namespace qg = qdstar::gravity;

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: %s N [uniform|plummer] [theta] [alpha] [leaf_size] [group_size]\n", argv[0]); return 2; }
  const auto n = static_cast<std::size_t>(std::atol(argv[1]));
  const std::string dist = argc > 2 ? argv[2] : "uniform";
  qg::Options opt;
  opt.G = 1;
  if (argc > 3) opt.theta = std::atof(argv[3]);
  if (argc > 4) opt.alpha = std::atof(argv[4]);
  if (argc > 5) opt.leaf_size = std::atoi(argv[5]);
  if (argc > 6) opt.group_size = std::atoi(argv[6]);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  qg::PointSet s;
  while (s.size() < n) {
    double r, rho;
    if (dist == "plummer") {
      r = 1.0 / std::sqrt(std::pow(u(rng), -2.0 / 3.0) - 1.0);
      if (r > 20) continue;
      rho = 3.0 / (4 * std::numbers::pi) * std::pow(1 + r * r, -2.5);
    } else {
      r = std::cbrt(u(rng));
      rho = 3.0 / (4 * std::numbers::pi);
    }
    const double ct = 2 * u(rng) - 1, ph = 2 * std::numbers::pi * u(rng), st = std::sqrt(1 - ct * ct);
    s.x[0].push_back(r * st * std::cos(ph)); s.x[1].push_back(r * st * std::sin(ph)); s.x[2].push_back(r * ct);
    s.m.push_back(1.0 / static_cast<double>(n));
    s.h.push_back(std::cbrt(1.0 / (static_cast<double>(n) * rho)));
  }
  using clk = std::chrono::steady_clock;
  // Process CPU time (all threads), s: less sensitive than wall time to other jobs on a shared machine.
  const auto cpu = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  qg::Tree t;
  const auto tb = clk::now();
  t.build(s, opt.leaf_size);  // first build: allocates (a simulation rebuilds the same Tree each step)
  const double c0 = cpu();
  const auto t0 = clk::now();
  t.build(s, opt.leaf_size);
  const auto t1 = clk::now();
  const double c1 = cpu();
  qg::Field f0, f;
  t.field_at_sources(opt, f0);  // first call: geometric pass + relative pass
  const auto aref = qg::magnitudes(f0);
  const auto t2 = clk::now();
  const double c2 = cpu();
  t.field_at_sources(opt, f, &aref);  // as in a simulation step: |a| of the previous step
  const auto t3 = clk::now();
  const double c3 = cpu();
  // Direct sum on 1000 random targets.
  const std::size_t m = std::min<std::size_t>(n, 1000);
  qg::PointSet tg;
  std::vector<std::int64_t> self;
  std::vector<std::size_t> pick;
  for (std::size_t k = 0; k < m; ++k) pick.push_back(static_cast<std::size_t>(u(rng) * static_cast<double>(n)) % n);
  for (auto i : pick) {
    for (int k = 0; k < 3; ++k) tg.x[k].push_back(s.x[k][i]);
    tg.m.push_back(s.m[i]); tg.h.push_back(s.h[i]);
    self.push_back(static_cast<std::int64_t>(i));
  }
  qg::Field fd;
  qg::direct_sum(s, tg, &self, opt, fd);
  std::vector<double> e, ep;
  for (std::size_t k = 0; k < m; ++k) {
    ep.push_back(std::abs(f.phi[pick[k]] - fd.phi[k]) / std::abs(fd.phi[k]));
    double d2 = 0, a2 = 0;
    for (int c = 0; c < 3; ++c) {
      d2 += std::pow(f.a[c][pick[k]] - fd.a[c][k], 2);
      a2 += fd.a[c][k] * fd.a[c][k];
    }
    e.push_back(std::sqrt(d2 / a2));
  }
  std::sort(e.begin(), e.end());
  std::sort(ep.begin(), ep.end());
  auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("{\"n\": %zu, \"distribution\": \"%s\", \"theta\": %g, \"alpha\": %g, \"leaf\": %d, \"group\": %d, \"first_build_s\": %.4f, \"build_s\": %.4f, \"build_cpu_s\": %.4f, "
              "\"first_field_s\": %.4f, \"field_s\": %.4f, \"field_cpu_s\": %.4f, \"ns_per_particle\": %.1f, \"err_median\": %.3e, "
              "\"err_p99\": %.3e, \"err_max\": %.3e, \"phi_err_p99\": %.3e, \"phi_err_max\": %.3e}\n",
              n, dist.c_str(), opt.theta, opt.alpha, opt.leaf_size, opt.group_size, sec(tb, t0), sec(t0, t1), c1 - c0, sec(t1, t2), sec(t2, t3), c3 - c2,
              1e9 * (sec(t0, t1) + sec(t2, t3)) / static_cast<double>(n), e[e.size() / 2], e[e.size() * 99 / 100], e.back(),
              ep[ep.size() * 99 / 100], ep.back());
  return 0;
}
