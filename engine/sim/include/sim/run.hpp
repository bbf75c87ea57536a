// qdstar engine: run one scene to its end. Files are not written here: the caller's Observer gets
// snapshots as plain arrays and progress as numbers.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "results/results.hpp"
#include "scene/scene.hpp"
#include "sim/checkpoint.hpp"

namespace qdstar::sim {

/// One per-particle array of a snapshot, as the particle-field registry describes it
/// (core/particles.hpp; sim/snapshot.hpp copies them). Storage writes it as /PartType0/<name>.
struct SnapshotField {
  using Values = std::variant<std::vector<double>, std::vector<std::uint64_t>, std::vector<std::int32_t>>;
  std::string name;    ///< dataset name, e.g. "Density"
  std::string unit;    ///< SI unit, e.g. "kg/m^3" ("1": dimensionless)
  int components = 1;  ///< values per particle: 1 scalar, 3 vector, 9 tensor (3 x 3, row-major); padded with 0
  Values values;       ///< particle-major: values[components * i + c]

  std::size_t size() const { return std::visit([](const auto& v) { return v.size(); }, values); }
};

/// Particle data copied out for output (the moving particles), SI units.
struct Snapshot {
  double time = 0;                      ///< s
  int dimension = 1;
  std::vector<double> box;              ///< periodic box lengths (0 where open), 3 values, m
  std::vector<SnapshotField> fields;    ///< in the registry's order

  /// The field named `name`, or nullptr.
  const SnapshotField* find(std::string_view name) const {
    for (const auto& f : fields)
      if (f.name == name) return &f;
    return nullptr;
  }
  SnapshotField* find(std::string_view name) {
    return const_cast<SnapshotField*>(static_cast<const Snapshot&>(*this).find(name));
  }
  /// Number of particles: rows of the first field (0 without fields).
  std::size_t particles() const { return fields.empty() ? 0 : fields.front().size() / static_cast<std::size_t>(fields.front().components); }
  /// The values of field `name` as T; throws std::out_of_range when there is no such field of type T.
  template <class T>
  const std::vector<T>& values(std::string_view name) const {
    const SnapshotField* f = find(name);
    const auto* v = f ? std::get_if<std::vector<T>>(&f->values) : nullptr;
    if (!v) throw std::out_of_range("snapshot has no field " + std::string(name) + " of that type");
    return *v;
  }
  /// Append a field with values of type T; returns its values.
  template <class T>
  std::vector<T>& add(std::string name, std::string unit, int components) {
    fields.push_back({std::move(name), std::move(unit), components, std::vector<T>{}});
    return std::get<std::vector<T>>(fields.back().values);
  }
};

struct Progress {
  std::int64_t step = 0;
  double t = 0, dt = 0, t_end = 0;      ///< s
  double energy_relative_error = 0;
  double wall_seconds = 0;
  const char* phase = "";               ///< body scenes: "settle", "hydro", "gravity"
  double largest_remnant_mass_fraction = -1;  ///< collisions: M_lr/M_t at the last analysis (-1: none yet)
  /// Individual time steps (hydro): particle rate updates so far, and N x steps at the smallest bin
  /// (what one global step would have made); -1 on one global step.
  std::int64_t particle_updates = -1, global_updates = -1;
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
