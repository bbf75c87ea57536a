// qdstar engine: body scenes (docs/physics.md, section 10b: self-gravity, bodies, collisions and Q_D*).
// Each driver is its own unit:
//  settle.cpp     settled bodies and their cache key
//  collision.cpp  a collision: set-up, the hydro phase (phase 1), then gravity_phase.cpp (phase 2);
//                 remnant_history.cpp holds its samples and the hydro phase's outcome test
//  search.cpp     the Q_D* search: analysis::next_step() picks each impactor
//  sphere.cpp     settle, then evolve undamped (the equilibrium test)
//  evrard.cpp     Evrard (1988) collapse, G = M = R = 1
#include "sim/bodies.hpp"

#include <variant>

#include "sim/body_driver.hpp"

namespace qdstar::sim {

const char* const kCollisionDriver = "collision/2";  // 2: history samples carry kinetic_energy_fraction

Result run_body_scene(const scene::Scene& sc, Observer& obs, BodyCache& cache, const Checkpoint* resume) {
  detail::Ctx c{sc, obs, cache, 1.0, true, {}};
  c.eta = sc.solver.eta > 0 ? sc.solver.eta : scene::default_eta(sc.solver, 3);
  c.gravity = sc.physics.self_gravity != scene::Physics::Gravity::kOff;
  c.grav.theta = sc.physics.theta;
  c.grav.alpha = sc.physics.alpha;
  Result r;
  try {
    if (resume && !std::holds_alternative<scene::Collision>(sc.problem))
      throw NumericalFailure("only collisions resume from a checkpoint (this scene restarts from t = 0)");
    if (const auto* col = std::get_if<scene::Collision>(&sc.problem)) r = detail::run_collision(c, *col, resume).r;
    else if (const auto* q = std::get_if<scene::QdstarSearch>(&sc.problem)) r = detail::run_search(c, *q);
    else if (const auto* sp = std::get_if<scene::Sphere>(&sc.problem)) r = detail::run_sphere(c, *sp);
    else if (const auto* e = std::get_if<scene::Evrard>(&sc.problem)) r = detail::run_evrard(c, *e);
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  return r;
}

}  // namespace qdstar::sim
