// qdstar engine: wall time per phase of a simulation's steps (the profile docs/benchmarks.md tabulates).
#pragma once
#include <algorithm>
#include <chrono>
#include <sstream>
#include <string>

namespace qdstar::sim {

/// Wall time per phase of the steps so far, s (the profile that docs/benchmarks.md tabulates).
struct PhaseTimes {
  double lists = 0;      ///< neighbour search (Verlet lists with a skin, rebuilt when needed)
  double density = 0;    ///< density and h (Newton iteration)
  double eos = 0;        ///< pressure and sound speed
  double gradients = 0;  ///< corrected gradients (GSPH second order)
  double gravity = 0;    ///< tree build and walk
  double force = 0;      ///< pair forces (Riemann solves)
  double other = 0;      ///< time step, update, checks
  double total() const { return lists + density + eos + gradients + gravity + force + other; }
  /// One line: each phase's share of the total.
  std::string describe() const {
    const double t = std::max(total(), 1e-300);
    std::ostringstream os;
    os.precision(1);
    os << std::fixed << "time per phase: lists " << 100 * lists / t << "%, density " << 100 * density / t
       << "%, EOS " << 100 * eos / t << "%, gradients " << 100 * gradients / t << "%, gravity "
       << 100 * gravity / t << "%, force " << 100 * force / t << "%, other " << 100 * other / t << "% of "
       << total() << " s";
    return os.str();
  }
};

/// Adds the wall time from construction to destruction to one phase's seconds.
class PhaseTimer {
 public:
  explicit PhaseTimer(double& sink) : sink_(sink), t0_(std::chrono::steady_clock::now()) {}
  ~PhaseTimer() { sink_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double& sink_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace qdstar::sim
