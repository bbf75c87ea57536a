// Checkpoint and resume: a run stopped at a checkpoint and resumed from it ends bit for bit where an
// uninterrupted run ends (same thread count), for a hydro scene and for a collision checkpointed in
// each of its two phases. A checkpoint of another kind is refused with a reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <optional>

#include "sim/bodies.hpp"
#include "sim/run.hpp"

namespace sc = qdstar::scene;
namespace sm = qdstar::sim;

namespace {

/// Keeps the last snapshot; checkpoints (and then stops) at the first progress report that
/// satisfies `when`.
class Recorder : public sm::Observer {
 public:
  std::function<bool(const sm::Progress&)> when;
  std::optional<sm::Checkpoint> checkpoint;
  sm::Snapshot last;
  int snapshots = 0;
  sm::Progress progress;

  void on_progress(const sm::Progress& p) override { progress = p; }
  void on_snapshot(const sm::Snapshot& s) override { last = s; ++snapshots; }
  bool want_checkpoint() override { return when && !checkpoint && when(progress); }
  void on_checkpoint(const sm::Checkpoint& cp) override { checkpoint = cp; }
  bool should_stop() override { return checkpoint.has_value(); }
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// Every field of two snapshots, doubles compared bit for bit.
void expect_same_snapshot(const sm::Snapshot& a, const sm::Snapshot& b) {
  EXPECT_EQ(a.time, b.time);
  ASSERT_EQ(a.fields.size(), b.fields.size());
  for (std::size_t k = 0; k < a.fields.size(); ++k) {
    EXPECT_EQ(a.fields[k].name, b.fields[k].name);
    if (const auto* da = std::get_if<std::vector<double>>(&a.fields[k].values))
      EXPECT_TRUE(same_bits(*da, std::get<std::vector<double>>(b.fields[k].values))) << a.fields[k].name;
    else
      EXPECT_EQ(a.fields[k].values, b.fields[k].values) << a.fields[k].name;
  }
}

sc::Scene sod() {
  sc::Scene s;
  s.dimension = 1;
  s.t_end = 0.2;
  sc::ShockTube t;
  t.left = {1.0, 0.0, 1.0, std::nullopt};
  t.right = {0.125, 0.0, 0.1, std::nullopt};
  t.particles = 400;
  s.problem = t;
  s.solver.threads = 2;
  return s;
}

sc::Scene small_collision() {
  sc::Scene s;
  s.dimension = 3;
  sc::Collision c;
  c.target = {1e4, "basalt", 300};
  c.target.settle = false;
  c.impactor = {2500, "basalt", 0};
  c.impactor.settle = false;
  c.speed = 3000;
  c.angle_degrees = 45;
  s.problem = c;
  s.solver.threads = 2;
  return s;
}

/// Uninterrupted run, then a run stopped at the checkpoint `when` picks and a resumed one.
/// `phase`: the collision phase the checkpoint must be in (0: not a collision).
void check_resume_into(const sc::Scene& scene, std::function<bool(const sm::Progress&)> when, int phase,
                       sm::Checkpoint& taken) {
  sm::BodyCache cache;
  Recorder full;
  const auto a = sm::run(scene, full, cache);
  ASSERT_TRUE(a.ok) << a.error;

  Recorder first;
  first.when = when;
  const auto stopped = sm::run(scene, first, cache);
  ASSERT_TRUE(first.checkpoint.has_value()) << "no checkpoint was taken";
  EXPECT_FALSE(stopped.ok);
  if (phase > 0) {
    EXPECT_EQ(first.checkpoint->scalars.at("phase"), phase);
  }

  taken = *first.checkpoint;
  Recorder second;
  const auto b = sm::run(scene, second, cache, &*first.checkpoint);
  ASSERT_TRUE(b.ok) << b.error;
  // The snapshots after the checkpoint (none when the gravity-only phase resumes: its last
  // snapshot is the hydro phase's end).
  if (phase == 2) EXPECT_EQ(second.snapshots, 0);
  else expect_same_snapshot(full.last, second.last);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.energy_relative_error, b.energy_relative_error);
  // The physics reads the same; how the run went (the resumption, wall times) is provenance.
  EXPECT_EQ(a.physics, b.physics);
  EXPECT_FALSE(b.provenance.empty());
  using qdstar::results::CollisionResult;
  ASSERT_EQ(std::holds_alternative<CollisionResult>(a.problem), std::holds_alternative<CollisionResult>(b.problem));
  if (!std::holds_alternative<CollisionResult>(a.problem)) return;
  const auto& ca = std::get<CollisionResult>(a.problem);
  const auto& cb = std::get<CollisionResult>(b.problem);
  ASSERT_TRUE(ca.outcome.has_value() && cb.outcome.has_value());
  EXPECT_TRUE(ca.outcome == cb.outcome);  // every field, bit for bit
  EXPECT_EQ(ca.history.size(), cb.history.size());
  for (std::size_t i = 0; i < std::min(ca.history.size(), cb.history.size()); ++i)
    EXPECT_TRUE(ca.history[i] == cb.history[i]) << i;
}

/// check_resume_into(); returns the checkpoint the resumed run started from.
sm::Checkpoint check_resume(const sc::Scene& scene, std::function<bool(const sm::Progress&)> when, int phase = 0) {
  sm::Checkpoint taken;
  check_resume_into(scene, std::move(when), phase, taken);
  return taken;
}

}  // namespace

TEST(Checkpoint, ShockTubeResumesBitForBit) {
  check_resume(sod(), [](const sm::Progress& p) { return p.t > 0.07; });
}

// Standard SPH's switch keeps one alpha per particle (docs/physics.md section 5): a resume that lost it
// would restart every alpha at the floor and differ from the uninterrupted run.
TEST(Checkpoint, ShockTubeWithStandardSphResumesBitForBit) {
  sc::Scene s = sod();
  s.solver.scheme = sc::Scheme::kSPH;
  check_resume(s, [](const sm::Progress& p) { return p.t > 0.07; });
}

TEST(Checkpoint, CollisionResumesInTheHydroPhase) {
  check_resume(small_collision(), [](const sm::Progress& p) { return p.step == 40; }, 1);
}

// Individual time steps (docs/physics.md section 6b): a checkpoint taken inside a cycle, with the
// particles in several bins and some of them inactive, carries the bins, the tick and the cycle's
// position; the resumed run ends bit for bit where the uninterrupted one does.
TEST(Checkpoint, CollisionWithTimeBinsResumesFromMixedBins) {
  sc::Scene s = small_collision();
  s.solver.time_bins = 4;
  const sm::Checkpoint cp = check_resume(s, [](const sm::Progress& p) { return p.step == 41; }, 1);
  const std::vector<double>& bins = cp.arrays.at("sim.bins.bin");
  const auto [lo, hi] = std::minmax_element(bins.begin(), bins.end());
  EXPECT_GE(*hi - *lo, 1) << "the checkpoint's particles are all in one bin";
  const double now = cp.scalars.at("sim.bins.now"), cycle = cp.scalars.at("sim.bins.cycle");
  EXPECT_GT(now, 0);
  EXPECT_LT(now, cycle) << "the checkpoint fell on a cycle's end (every particle due)";
  EXPECT_EQ(cp.scalars.at("sim.bins.fresh"), 0);
}

TEST(Checkpoint, CollisionResumesInTheGravityPhase) {
  // The gravity-only phase reports progress at each analysis, with step = hydro steps + its own.
  sm::BodyCache cache;
  Recorder probe;
  const auto a = sm::run(small_collision(), probe, cache);
  ASSERT_TRUE(a.ok) << a.error;
  const auto hydro_steps = a.steps;
  check_resume(small_collision(), [hydro_steps](const sm::Progress& p) { return p.step > hydro_steps + 5; }, 2);
}

TEST(Checkpoint, AnotherKindIsRefused) {
  sm::Checkpoint cp;
  cp.driver = "collision/1";
  sm::Observer obs;
  sm::BodyCache cache;
  const auto r = sm::run(sod(), obs, cache, &cp);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("another kind"), std::string::npos) << r.error;
}

TEST(Checkpoint, ResumeRefusalNamesTheMismatch) {
  sm::Checkpoint cp;
  cp.driver = sm::kCollisionDriver;
  EXPECT_EQ(sm::resume_refusal(small_collision(), cp), "");
  cp.driver = "collision/1";  // the layout before the history gained kinetic energy
  EXPECT_NE(sm::resume_refusal(small_collision(), cp).find("another kind (collision/1)"), std::string::npos);
  EXPECT_NE(sm::resume_refusal(sod(), cp).find("another kind"), std::string::npos);
  cp.driver = "hydro/1/1";
  EXPECT_EQ(sm::resume_refusal(sod(), cp), "") << "sod() is 1D";
}
