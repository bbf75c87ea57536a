// qdstar engine: the drivers of body scenes (collision, Q_D* search, equilibrium sphere, Evrard
// collapse), their settled bodies (sim/settle.hpp) and the search as data (sim/search.hpp). See
// docs/physics.md, section 10b (self-gravity, bodies, collisions and Q_D*).
#pragma once
#include "scene/scene.hpp"
#include "sim/checkpoint.hpp"
#include "sim/run.hpp"
#include "sim/search.hpp"
#include "sim/settle.hpp"

namespace qdstar::sim {

/// Checkpoint layout of a collision (changing it: bump the version).
extern const char* const kCollisionDriver;

/// Body scenes (Collision, QdstarSearch, Sphere, Evrard): called by run().
Result run_body_scene(const scene::Scene& sc, Observer& obs, BodyCache& cache, const Checkpoint* resume = nullptr);

}  // namespace qdstar::sim
