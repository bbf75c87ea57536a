// qdstar engine: the Q_D* search as data (plan, trial scenes, trial records, final fields), shared by
// run() and a scheduler that runs the trials as separate jobs. See docs/physics.md, section 10b
// ("Q_D* search").
#pragma once
#include <cstddef>
#include <string>

#include "analysis/qdstar_search.hpp"
#include "scene/scene.hpp"
#include "sim/run.hpp"

namespace qdstar::sim {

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
/// A finished trial for analysis::next_step, from the collision's outcome (zeros where the collision
/// has none: it failed), `ok` as the caller judged it.
analysis::Trial trial_of(const Result& collision, bool ok);
/// One entry of the search's runs for a finished trial (zeros where the collision has no outcome).
results::TrialRecord trial_record(const Result& collision);
/// The search's estimate (qdstar, its uncertainty, q_rd_star, ...) from the final decision, into
/// r's SearchResult; r.ok and r.error from the decision.
void search_fields(const SearchPlan& plan, const analysis::Decision& d, std::size_t runs, Result& r);

}  // namespace qdstar::sim
