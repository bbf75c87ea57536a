// qdstar engine: run one scene to its end. Files are not written here: the caller's Observer gets
// snapshots as plain arrays and progress as numbers.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "results/results.hpp"
#include "scene/scene.hpp"
#include "sim/checkpoint.hpp"

namespace qdstar::sim {

/// Particle data copied out for output, padded to 3 components (SI units).
struct Snapshot {
  double time = 0;                      ///< s
  int dimension = 1;
  std::vector<double> x, v;             ///< positions (m) and velocities (m/s), 3 per particle
  std::vector<double> m, rho, p, u, h;  ///< kg, kg/m^3, Pa, J/kg, m
  std::vector<std::uint64_t> id;
  std::vector<std::int32_t> material;
  std::vector<double> box;              ///< periodic box lengths (0 where open), 3 values, m
};

struct Progress {
  std::int64_t step = 0;
  double t = 0, dt = 0, t_end = 0;      ///< s
  double energy_relative_error = 0;
  double wall_seconds = 0;
  const char* phase = "";               ///< body scenes: "settle", "hydro", "gravity"
  double largest_remnant_mass_fraction = -1;  ///< collisions: M_lr/M_t at the last analysis (-1: none yet)
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_progress(const Progress&) {}
  /// Called for the initial state and each requested output time.
  virtual void on_snapshot(const Snapshot&) {}
  /// Polled every step: return true to stop early (cancel, or a server that drains). A driver asks
  /// want_checkpoint() first, so a drain can checkpoint before it stops.
  virtual bool should_stop() { return false; }
  /// Polled every step (the gravity-only phase: at each analysis): true = call on_checkpoint now.
  virtual bool want_checkpoint() { return false; }
  /// A checkpoint of the run: pass it back to run() to resume where it was written.
  virtual void on_checkpoint(const Checkpoint&) {}
};

/// The typed result of a run (common/results/results.hpp: the common core, and per kind of scene a
/// part with named members; one JSON mapping in results/results_json.hpp, outside the engine).
using L1Error = results::L1Error;
using Result = results::Result;

class BodyCache;
struct Checkpoint;

/// Empty if `cp` can resume `scene` (its driver and layout version are the ones this build writes for
/// such a scene); else why not. A caller holding a stale checkpoint (another version, after an
/// upgrade) starts the scene from t = 0 instead of failing it.
std::string resume_refusal(const scene::Scene& scene, const Checkpoint& cp);

/// Validate and run. Never throws for numerical trouble: Result.ok = false with the reason.
/// Throws qdstar::InvalidInput for bad scenes.
Result run(const scene::Scene& scene, Observer& observer);
/// The same with a cache of settled bodies shared across runs (a campaign settles each body once),
/// resuming from `resume` (a checkpoint this scene's run gave on_checkpoint) when not null. A
/// resumed run gives the same result as an uninterrupted one (bit for bit with the same thread
/// count); it does not repeat the snapshots written before the checkpoint.
Result run(const scene::Scene& scene, Observer& observer, BodyCache& cache, const Checkpoint* resume = nullptr);

}  // namespace qdstar::sim
