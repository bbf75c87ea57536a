// qdstar engine: settled bodies (a lattice body relaxed to hydrostatic equilibrium) and their cache.
// See docs/physics.md, section 10b ("Bodies").
#pragma once
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "scene/scene.hpp"
#include "sim/checkpoint.hpp"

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
  std::int64_t settle_gravity_passes = 0;  ///< tree-gravity passes made while settling (kSettleGravityDrift)
  double rest_speed = 0;       ///< rms speed over the escape speed when settling ended (0: not settled)
  bool at_rest = false;        ///< the last stage ended early, at rest (SettleStage::rest_speed)

  /// The scalars above by checkpoint name (typed state, sim/checkpoint.hpp).
  template <class S, class V>
  static void visit(S& b, V&& v) {
    v("mass", b.mass); v("radius", b.radius); v("particle_mass", b.particle_mass); v("spacing", b.spacing);
    v("central_pressure", b.central_pressure); v("settle_time", b.settle_time); v("settle_wall", b.settle_wall);
    v("settle_steps", b.settle_steps); v("settle_gravity_passes", b.settle_gravity_passes);
    v("rest_speed", b.rest_speed); v("at_rest", b.at_rest);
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
/// times 2R/c, with velocity damping. A stage with `rest_speed` > 0 ends early, after at least
/// `min_crossing_times`, at the first step where the body's rms speed is below `rest_speed` times its
/// escape speed sqrt(2GM/R) (true G).
struct SettleStage {
  double gravity_factor = 1;
  double crossing_times = 0;
  double rest_speed = 0;         ///< fraction of the escape speed; 0: the stage runs its whole length
  double min_crossing_times = 0; ///< crossing times 2R/c before the rest test applies
};

/// The rest test of the last settling stage: rms speed below 1e-3 of the escape speed. Under damping
/// dv/dt = a - v/tau a particle held by a steady residual acceleration a moves at v = a tau, so the rms
/// speed measures the unbalanced force; released, the body rings at speeds of the same order (a 10 km
/// body of 2e4 particles: damped 3.8e-4 after the whole stage, 1.09e-3 over the next ten crossing times
/// undamped; the equilibrium test allows 1e-2). Docs/physics.md section 10b, "Bodies".
inline constexpr double kSettleRestSpeed = 1e-3;
inline constexpr double kSettleMinFinal = 0.5;  ///< crossing times under the true gravity before the rest test
/// The settling schedule of a body whose hydrostatic central pressure is `central_pressure` (Pa) in a
/// material of bulk modulus `bulk_modulus` (Tillotson A, Pa): five crossing times at most. The first
/// 2.5 run under gravity raised by k = min(20, 0.01 A / P_c) (at least 1; the boosted central
/// compression stays below 1%), stepped down k, k/4, k/10, to compact the tension-free surface layer,
/// whose particles (SPH density below rho0, P = 0) otherwise creep inward under the true gravity for
/// tens of crossing times; the last 2.5 under the true gravity, ending early at rest (kSettleRestSpeed,
/// after kSettleMinFinal) (docs/physics.md section 10b, "Bodies").
std::vector<SettleStage> settle_schedule(double central_pressure, double bulk_modulus);

/// While settling, the tree field is recomputed only once some particle has moved farther than this
/// fraction of the body radius since the last pass (Extras::gravity_reuse_drift): the field then
/// errs by at most 2 x 3 x 3e-4 = 1.8e-3 of the surface gravity (target and sources each moved <= 3e-4 R;
/// the field's gradient is at most 4 pi G rho = 3 g_surface/R), near the tree's own force error, in a
/// relaxation whose end state is checked undamped (Bodies.EquilibriumSphereStaysAtRest). A 10 km body
/// moves less than that in a whole stage: its 2e4-particle settling makes 4 passes in 1,125 steps.
inline constexpr double kSettleGravityDrift = 3e-4;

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

/// The cache key of a settled body: every parameter that changes the settled particles (material,
/// radius R in m, count n, particle mass in kg, eta, the solver, G in m^3/(kg s^2), gravity on/off) and
/// the version of the settling procedure ("settle=4": the last stage ends at rest). The scheme and the interpolation go in by name
/// (scene::name), e.g. "basalt|R=10000|n=2000|m=...|eta=1|scheme=gsph|order=2|interp=linear|G=...|grav=1|settle=4".
/// Keys written before the names (scheme=0, interp=1: up to commit 95ff8b1) are no longer found: such
/// a body is settled again once and stored under its new key (the old file stays, unused).
std::string body_key(const scene::Solver& solver, double eta, double G, bool gravity, const std::string& material,
                     double R, long n, double m_part);

}  // namespace qdstar::sim
