// qdstar engine: settled bodies and their cache; the drivers of body scenes (collision, Q_D* search,
// equilibrium sphere, Evrard collapse). See docs/physics.md, "Bodies and collisions".
#pragma once
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "analysis/qdstar_search.hpp"
#include "core/particles.hpp"
#include "scene/scene.hpp"
#include "sim/checkpoint.hpp"
#include "sim/run.hpp"

namespace qdstar::sim {

/// A body at rest, centred at the origin, in hydrostatic equilibrium.
struct SettledBody {
  Particles<3> particles;      ///< material id 0 (the caller re-labels)
  double mass = 0;             ///< kg
  double radius = 0;           ///< nominal radius, m
  double particle_mass = 0;    ///< kg
  double spacing = 0;          ///< lattice nearest-neighbour distance, m
  double central_pressure = 0; ///< hydrostatic model, Pa
  double settle_time = 0;      ///< simulated relaxation time, s (0: not settled)
  double settle_wall = 0;      ///< wall time spent settling, s
  std::int64_t settle_steps = 0;

  /// The scalars above by checkpoint name (typed state, sim/checkpoint.hpp).
  template <class S, class V>
  static void visit(S& b, V&& v) {
    v("mass", b.mass); v("radius", b.radius); v("particle_mass", b.particle_mass); v("spacing", b.spacing);
    v("central_pressure", b.central_pressure); v("settle_time", b.settle_time); v("settle_wall", b.settle_wall);
    v("settle_steps", b.settle_steps);
  }
};

/// A settled body as checkpoint data (driver "body/1"), e.g. for a cache on disk.
inline Checkpoint to_checkpoint(const SettledBody& b) {
  Checkpoint cp;
  cp.driver = "body/1";
  save_particles(b.particles, "", cp);
  save_state(cp, "", b);
  return cp;
}
/// The inverse of to_checkpoint; throws NumericalFailure for a checkpoint of another kind.
inline SettledBody body_from_checkpoint(const Checkpoint& cp) {
  if (cp.driver != "body/1") throw NumericalFailure("checkpoint: not a settled body (driver " + cp.driver + ")");
  SettledBody b;
  b.particles = restore_particles<3>(cp, "");
  restore_state(cp, "", b);
  return b;
}

/// One stage of settling: gravity scaled by `gravity_factor` for `crossing_times` sound-crossing
/// times 2R/c, with velocity damping.
struct SettleStage {
  double gravity_factor = 1;
  double crossing_times = 0;
};
/// The settling schedule of a body whose hydrostatic central pressure is `central_pressure` (Pa) in a
/// material of bulk modulus `bulk_modulus` (Tillotson A, Pa): five crossing times in all. The first
/// 2.5 run under gravity raised by k = min(20, 0.01 A / P_c) (at least 1; the boosted central
/// compression stays below 1%), stepped down k, k/4, k/10, to compact the tension-free surface layer,
/// whose particles (SPH density below rho0, P = 0) otherwise creep inward under the true gravity for
/// tens of crossing times; the last 2.5 under the true gravity (docs/physics.md, "Bodies").
std::vector<SettleStage> settle_schedule(double central_pressure, double bulk_modulus);

/// Settled bodies by their parameters (material, radius, particle mass or count, solver, gravity).
/// Thread-safe; the server may subclass it to keep bodies on disk.
class BodyCache {
 public:
  virtual ~BodyCache() = default;
  virtual std::shared_ptr<const SettledBody> find(const std::string& key) {
    std::lock_guard<std::mutex> lk(mu_);
    const auto it = bodies_.find(key);
    return it == bodies_.end() ? nullptr : it->second;
  }
  virtual void store(const std::string& key, std::shared_ptr<const SettledBody> b) {
    std::lock_guard<std::mutex> lk(mu_);
    bodies_[key] = std::move(b);
  }
  std::size_t size() const { std::lock_guard<std::mutex> lk(mu_); return bodies_.size(); }

 private:
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const SettledBody>> bodies_;
};

/// A Q_D* search as data, so that a scheduler (the server) can run its trials as separate jobs and
/// reach the same answer as run() does in one call.
struct SearchPlan {
  analysis::SearchSpec spec;   ///< target mass (hydrostatic model), Q quantum, first guess, max runs
  double ls12_c19 = 0, ls12_c5 = 0;  ///< Leinhardt & Stewart 2012 predictions, J/kg
  double rho0 = 0;             ///< target reference density, kg/m^3
  std::string first_line;      ///< the physics line that opens the search
};
/// The plan of a scene with a QdstarSearch (no settling needed).
SearchPlan search_plan(const scene::Scene& qdstar_scene);
/// The collision scene of the trial at specific impact energy q (J/kg).
scene::Scene search_trial(const scene::Scene& qdstar_scene, double q);
/// A finished trial for analysis::next_step, from the collision's summary fields.
analysis::Trial trial_of(const std::map<std::string, double>& fields, bool ok);
/// One entry of Result::runs for a finished trial.
std::map<std::string, double> trial_record(const Result& collision);
/// The search's result fields (qdstar, its uncertainty, q_rd_star, ...) from the final decision.
void search_fields(const SearchPlan& plan, const analysis::Decision& d, std::size_t runs, Result& r);

/// Body scenes (Collision, QdstarSearch, Sphere, Evrard): called by run().
/// Checkpoint layout of a collision (changing it: bump the version).
extern const char* const kCollisionDriver;

Result run_body_scene(const scene::Scene& sc, Observer& obs, BodyCache& cache, const Checkpoint* resume = nullptr);

}  // namespace qdstar::sim
