// qdstar engine: the remnant analysis of a collision as samples in time (docs/physics.md, section 10b,
// "Fragments and remnants"): the history a collision records, and the hydro phase's outcome test.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "analysis/remnant.hpp"
#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "results/results.hpp"

namespace qdstar::sim {

/// Vaporised mass fraction: sum m clamp((u - u_iv)/(u_cv - u_iv), 0, 1) over the total mass.
double vapour_fraction(const Particles<3>& p, const eos::MaterialTable& mats);

/// The sample at time t (s) in `phase` (1: hydro, 2: gravity only): the remnant statistics over the
/// target mass Mt (kg), the vaporised fraction `vap` and `ke`, the kinetic energy in the centre-of-mass
/// frame over the energy scale of the run.
results::CollisionSample collision_sample(double t, int phase, const analysis::RemnantStats& st, double Mt, double vap,
                                          double ke);

/// The hydro phase's outcome is set: over the hydro samples of the last `window` seconds (at least
/// `min_samples` of them), M_lr/M_t and the escaping mass fraction each moved by less than `tol`, and
/// the kinetic energy by less than `tol` of its mean. Pressure that merely rings in the remnant
/// moves none of them.
bool outcome_steady(const std::vector<results::CollisionSample>& h, double t, double window, double tol,
                    std::size_t min_samples);

/// A sample as a row of a checkpoint's history (the keys of summary.json's samples) and back.
std::map<std::string, double> checkpoint_row(const results::CollisionSample& s);
/// Throws NumericalFailure naming a missing key.
results::CollisionSample sample_of_row(const std::map<std::string, double>& row);

}  // namespace qdstar::sim
