// Tests for server/convert.cpp: JSON -> proto -> engine scene, and the errors users see.
#include "convert.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>

#include "core/error.hpp"
#include "demo.hpp"

namespace qdstar::server {
namespace {

// The contract example (docs/examples/sod.json).
constexpr const char* kSod =
    R"({"dimension": 1, "t_end": 0.2, "solver": {"scheme": "GSPH", "order": 2},
        "shock_tube": {"left": {"density": 1, "velocity": 0, "pressure": 1},
                       "right": {"density": 0.125, "velocity": 0, "pressure": 0.1},
                       "gamma": 1.4, "interface": 0.5, "length": 1.0, "particles": 800}})";

/// The InvalidInput thrown by `f`, or fails the test.
template <typename F>
InvalidInput expect_invalid(F&& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e;
  }
  ADD_FAILURE() << "no InvalidInput thrown";
  return InvalidInput("", "");
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Convert, ContractExampleLandsInTheRightFields) {
  const scene::Scene s = to_engine(parse_scene_json(kSod));
  EXPECT_EQ(s.dimension, 1);
  EXPECT_DOUBLE_EQ(s.t_end, 0.2);
  EXPECT_EQ(s.solver.scheme, scene::Scheme::kGSPH);
  EXPECT_EQ(s.solver.order, 2);
  ASSERT_TRUE(std::holds_alternative<scene::ShockTube>(s.problem));
  const auto& t = std::get<scene::ShockTube>(s.problem);
  EXPECT_DOUBLE_EQ(t.left.density, 1.0);
  EXPECT_DOUBLE_EQ(t.left.velocity, 0.0);
  ASSERT_TRUE(t.left.pressure.has_value());
  EXPECT_DOUBLE_EQ(*t.left.pressure, 1.0);
  EXPECT_FALSE(t.left.internal_energy.has_value());
  EXPECT_DOUBLE_EQ(t.right.density, 0.125);
  ASSERT_TRUE(t.right.pressure.has_value());
  EXPECT_DOUBLE_EQ(*t.right.pressure, 0.1);
  EXPECT_DOUBLE_EQ(t.gamma, 1.4);
  EXPECT_TRUE(t.material.empty());
  EXPECT_DOUBLE_EQ(t.interface, 0.5);
  EXPECT_DOUBLE_EQ(t.length, 1.0);
  EXPECT_EQ(t.particles, 800);
}

TEST(Convert, OmittedFieldsKeepEngineDefaults) {
  const scene::Scene s = to_engine(parse_scene_json(kSod));
  const scene::Scene d;
  const scene::Solver ds;
  EXPECT_EQ(s.snapshots, d.snapshots);
  EXPECT_EQ(s.name, "");
  EXPECT_EQ(s.solver.interpolation, ds.interpolation);
  EXPECT_EQ(s.solver.riemann, ds.riemann);
  EXPECT_EQ(s.solver.tillotson, ds.tillotson);
  EXPECT_DOUBLE_EQ(s.solver.cfl, ds.cfl);
  EXPECT_DOUBLE_EQ(s.solver.force_factor, ds.force_factor);
  EXPECT_DOUBLE_EQ(s.solver.eta, ds.eta);
  EXPECT_DOUBLE_EQ(s.solver.av_alpha, ds.av_alpha);
  EXPECT_DOUBLE_EQ(s.solver.av_beta, ds.av_beta);
  EXPECT_DOUBLE_EQ(s.solver.av_alpha_min, ds.av_alpha_min);
  EXPECT_DOUBLE_EQ(s.solver.av_decay, ds.av_decay);
  EXPECT_DOUBLE_EQ(s.solver.conductivity_alpha, ds.conductivity_alpha);
  EXPECT_EQ(s.solver.sph_symmetric_work, ds.sph_symmetric_work);
  EXPECT_DOUBLE_EQ(s.solver.dt_min, ds.dt_min);
  EXPECT_EQ(s.solver.threads, ds.threads);

  // A nearly empty scene: everything but the problem's kind is an engine default.
  const scene::Scene e = to_engine(parse_scene_json(R"({"noh": {}})"));
  EXPECT_EQ(e.dimension, d.dimension);
  EXPECT_DOUBLE_EQ(e.t_end, d.t_end);
  EXPECT_EQ(e.solver.scheme, ds.scheme);
  EXPECT_EQ(e.solver.order, ds.order);
  ASSERT_TRUE(std::holds_alternative<scene::Noh>(e.problem));
  EXPECT_EQ(std::get<scene::Noh>(e.problem).particles, scene::Noh{}.particles);
  EXPECT_DOUBLE_EQ(std::get<scene::Noh>(e.problem).gamma, scene::Noh{}.gamma);

  const auto sedov = std::get<scene::Sedov>(to_engine(parse_scene_json(R"({"sedov": {"particles": 8}})")).problem);
  EXPECT_EQ(sedov.particles, 8);
  EXPECT_DOUBLE_EQ(sedov.gamma, scene::Sedov{}.gamma);
  EXPECT_DOUBLE_EQ(sedov.energy, scene::Sedov{}.energy);
  const auto tube = std::get<scene::ShockTube>(to_engine(parse_scene_json(R"({"shock_tube": {}})")).problem);
  EXPECT_DOUBLE_EQ(tube.gamma, scene::ShockTube{}.gamma);
  EXPECT_DOUBLE_EQ(tube.interface, scene::ShockTube{}.interface);
  EXPECT_DOUBLE_EQ(tube.length, scene::ShockTube{}.length);
  EXPECT_EQ(tube.particles, scene::ShockTube{}.particles);
  EXPECT_FALSE(tube.left.pressure.has_value());
}

TEST(Convert, EveryEnumAndScalarMaps) {
  const scene::Scene s = to_engine(parse_scene_json(R"({
      "name": "x", "dimension": 2, "t_end": 1.5, "snapshots": 7,
      "solver": {"scheme": "SPH", "order": 1, "interpolation": "CUBIC", "riemann": "VAN_LEER",
                 "tillotson": "EFFECTIVE_GAMMA_GEOMETRIC", "cfl": 0.2, "force_factor": 0.1, "eta": 1.3,
                 "av_alpha": 0.5, "av_beta": 1.0, "av_alpha_min": 0.2, "av_decay": 0.15,
                 "conductivity_alpha": 0.7, "sph_symmetric_work": true, "dt_min": 1e-12, "threads": 3},
      "gresho": {"particles": 40}})"));
  EXPECT_EQ(s.name, "x");
  EXPECT_EQ(s.dimension, 2);
  EXPECT_DOUBLE_EQ(s.t_end, 1.5);
  EXPECT_EQ(s.snapshots, 7);
  EXPECT_EQ(s.solver.scheme, scene::Scheme::kSPH);
  EXPECT_EQ(s.solver.order, 1);
  EXPECT_EQ(s.solver.interpolation, scene::Interpolation::kCubic);
  EXPECT_EQ(s.solver.riemann, scene::RiemannSolver::kVanLeer);
  EXPECT_EQ(s.solver.tillotson, scene::TillotsonRiemann::kEffectiveGammaGeometric);
  EXPECT_DOUBLE_EQ(s.solver.cfl, 0.2);
  EXPECT_DOUBLE_EQ(s.solver.force_factor, 0.1);
  EXPECT_DOUBLE_EQ(s.solver.eta, 1.3);
  EXPECT_DOUBLE_EQ(s.solver.av_alpha, 0.5);
  EXPECT_DOUBLE_EQ(s.solver.av_beta, 1.0);
  EXPECT_DOUBLE_EQ(s.solver.av_alpha_min, 0.2);
  EXPECT_DOUBLE_EQ(s.solver.av_decay, 0.15);
  EXPECT_DOUBLE_EQ(s.solver.conductivity_alpha, 0.7);
  EXPECT_TRUE(s.solver.sph_symmetric_work);
  EXPECT_DOUBLE_EQ(s.solver.dt_min, 1e-12);
  EXPECT_EQ(s.solver.threads, 3);
  EXPECT_EQ(std::get<scene::Gresho>(s.problem).particles, 40);

  const auto a = to_engine(parse_scene_json(
      R"({"solver": {"interpolation": "POINT", "riemann": "ACOUSTIC", "tillotson": "ACOUSTIC"}, "noh": {}})"));
  EXPECT_EQ(a.solver.interpolation, scene::Interpolation::kPoint);
  EXPECT_EQ(a.solver.riemann, scene::RiemannSolver::kAcoustic);
  EXPECT_EQ(a.solver.tillotson, scene::TillotsonRiemann::kAcoustic);
  const auto b = to_engine(parse_scene_json(
      R"({"solver": {"interpolation": "LINEAR", "riemann": "EXACT", "tillotson": "EFFECTIVE_GAMMA_ARITHMETIC"},
          "noh": {"gamma": 1.4, "particles": 10}})"));
  EXPECT_EQ(b.solver.interpolation, scene::Interpolation::kLinear);
  EXPECT_EQ(b.solver.riemann, scene::RiemannSolver::kExact);
  EXPECT_EQ(b.solver.tillotson, scene::TillotsonRiemann::kEffectiveGammaArithmetic);
  EXPECT_DOUBLE_EQ(std::get<scene::Noh>(b.problem).gamma, 1.4);
  EXPECT_EQ(std::get<scene::Noh>(b.problem).particles, 10);
}

TEST(Convert, MaterialTubeKeepsInternalEnergy) {
  const auto t = std::get<scene::ShockTube>(to_engine(parse_scene_json(R"({"shock_tube": {"material": "basalt",
      "left": {"density": 2700, "velocity": 2000, "internal_energy": 0},
      "right": {"density": 2700, "velocity": 0, "internal_energy": 5}}})")).problem);
  EXPECT_EQ(t.material, "basalt");
  EXPECT_DOUBLE_EQ(t.left.velocity, 2000);
  ASSERT_TRUE(t.left.internal_energy.has_value());
  EXPECT_DOUBLE_EQ(*t.left.internal_energy, 0.0);  // explicit zero is kept (presence, not value)
  EXPECT_DOUBLE_EQ(*t.right.internal_energy, 5.0);
  EXPECT_FALSE(t.left.pressure.has_value());
}

TEST(Convert, LowerCamelCaseJsonNamesAreAccepted) {
  const auto s = to_engine(parse_scene_json(R"({"tEnd": 0.3, "shockTube": {"particles": 10}})"));
  EXPECT_DOUBLE_EQ(s.t_end, 0.3);
  EXPECT_EQ(std::get<scene::ShockTube>(s.problem).particles, 10);
}

TEST(Convert, UnknownFieldIsRejectedWithItsName) {
  auto e = expect_invalid([] { parse_scene_json(R"({"t_edn": 0.2, "noh": {}})"); });
  EXPECT_EQ(e.field(), "t_edn");
  EXPECT_NE(std::string(e.what()).find("unknown field"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("did you mean \"t_end\""), std::string::npos) << e.what();

  e = expect_invalid([] { parse_scene_json(R"({"solver": {"odrer": 2}, "noh": {}})"); });
  EXPECT_EQ(e.field(), "solver.odrer");
  EXPECT_NE(std::string(e.what()).find("order"), std::string::npos) << e.what();

  e = expect_invalid([] { parse_scene_json(R"({"shock_tube": {"left": {"densty": 1}}})"); });
  EXPECT_EQ(e.field(), "shock_tube.left.densty");
}

TEST(Convert, BadEnumValueIsRejected) {
  auto e = expect_invalid([] { parse_scene_json(R"({"solver": {"scheme": "GSHP"}, "noh": {}})"); });
  EXPECT_EQ(e.field(), "solver.scheme");
  const std::string what = e.what();
  EXPECT_NE(what.find("GSHP"), std::string::npos) << what;
  EXPECT_NE(what.find("allowed: GSPH, SPH"), std::string::npos) << what;

  e = expect_invalid([] { parse_scene_json(R"({"solver": {"riemann": "exact"}, "noh": {}})"); });
  EXPECT_EQ(e.field(), "solver.riemann");
  EXPECT_NE(std::string(e.what()).find("did you mean \"EXACT\""), std::string::npos) << e.what();

  // A number outside the enum parses (proto3 enums are open) but cannot become an engine value.
  e = expect_invalid([] { to_engine(parse_scene_json(R"({"solver": {"scheme": 7}, "noh": {}})")); });
  EXPECT_EQ(e.field(), "solver.scheme");
}

TEST(Convert, WrongJsonTypesAreRejected) {
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"shock_tube": {"particles": 80.5}})"); }).field(),
            "shock_tube.particles");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"shock_tube": {"particles": 1e12}})"); }).field(),
            "shock_tube.particles");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"t_end": true, "noh": {}})"); }).field(), "t_end");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"name": 3, "noh": {}})"); }).field(), "name");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"t_end": "soon", "noh": {}})"); }).field(), "t_end");
  // proto3 JSON's spellings of numbers in strings are accepted.
  EXPECT_DOUBLE_EQ(to_engine(parse_scene_json(R"({"t_end": "0.5", "noh": {}})")).t_end, 0.5);
  EXPECT_TRUE(std::isinf(to_engine(parse_scene_json(R"({"t_end": "Infinity", "noh": {}})")).t_end));
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"solver": [], "noh": {}})"); }).field(), "solver");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"([1, 2])"); }).field(), "scene");
  EXPECT_EQ(expect_invalid([] { parse_scene_json(R"({"noh": {})"); }).field(), "scene");  // not JSON
  // Integral floats are fine for integers.
  EXPECT_EQ(std::get<scene::Noh>(to_engine(parse_scene_json(R"({"noh": {"particles": 50.0}})")).problem).particles,
            50);
}

TEST(Convert, ExactlyOneProblem) {
  auto e = expect_invalid([] { to_engine(parse_scene_json(R"({"dimension": 1})")); });
  EXPECT_EQ(e.field(), "problem");
  e = expect_invalid([] { parse_scene_json(R"({"noh": {}, "sedov": {}})"); });
  EXPECT_EQ(e.field(), "sedov");
  EXPECT_NE(std::string(e.what()).find("noh"), std::string::npos) << e.what();
  // null means "not set" in proto3 JSON.
  EXPECT_TRUE(std::holds_alternative<scene::Sedov>(to_engine(parse_scene_json(R"({"noh": null, "sedov": {}})")).problem));
}

TEST(Convert, CanonicalJsonIsStable) {
  const auto a = canonical_json(parse_scene_json(kSod));
  const auto b = canonical_json(parse_scene_json(
      R"({"shock_tube": {"particles": 800, "length": 1.0, "interface": 0.5, "gamma": 1.4,
          "right": {"pressure": 0.1, "velocity": 0, "density": 0.125},
          "left": {"pressure": 1, "density": 1, "velocity": 0}},
          "solver": {"order": 2, "scheme": "GSPH"}, "t_end": 0.2, "dimension": 1})"));
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find("\"scheme\":\"GSPH\""), std::string::npos) << a;
  EXPECT_NE(a.find("\"shock_tube\""), std::string::npos) << a;
  // Round trip.
  EXPECT_EQ(canonical_json(parse_scene_json(a)), a);
}

TEST(Convert, StoredSceneReadsTheCanonicalFormBack) {
  v1::Scene msg;
  const scene::Scene first = load_scene(kSod, &msg);
  v1::Scene back;
  const scene::Scene again = stored_scene(canonical_json(msg), &back);
  EXPECT_EQ(canonical_json(back), canonical_json(msg));
  const auto& a = std::get<scene::ShockTube>(first.problem);
  const auto& b = std::get<scene::ShockTube>(again.problem);
  EXPECT_EQ(a.particles, b.particles);
  EXPECT_EQ(a.right.density, b.right.density);
  EXPECT_EQ(again.solver.order, 2);
  const InvalidInput e = expect_invalid([] { (void)stored_scene("{\"shock_tube\": 3}"); });
  EXPECT_EQ(e.field(), "scene");
}

TEST(Convert, TrialCollisionRoundTripsThroughProto) {
  // A Q_D* search's trial is built by the engine and stored through to_proto: to_engine must give
  // back the same collision, field for field (the mass ratio to the last bit).
  scene::Collision c;
  c.target = {10000, "granite", 1000, false};
  c.impactor.material = "iron";
  c.mass_ratio = 0.0123456789012345678;
  c.speed = 3000;
  c.angle_degrees = 45;
  v1::Scene m;
  m.set_dimension(3);
  *m.mutable_collision() = to_proto(c);
  const scene::Scene s = stored_scene(canonical_json(m));
  const auto& r = std::get<scene::Collision>(s.problem);
  EXPECT_EQ(r.target.radius, c.target.radius);
  EXPECT_EQ(r.target.material, c.target.material);
  EXPECT_EQ(r.target.particles, c.target.particles);
  EXPECT_EQ(r.target.settle, c.target.settle);
  EXPECT_EQ(r.impactor.material, c.impactor.material);
  EXPECT_EQ(r.impactor.radius, 0.0);
  EXPECT_EQ(r.impactor.settle, true);
  EXPECT_EQ(r.mass_ratio, c.mass_ratio);
  EXPECT_EQ(r.speed, c.speed);
  EXPECT_EQ(r.angle_degrees, c.angle_degrees);
  // Engine defaults stay unset in the stored form.
  EXPECT_FALSE(m.collision().impactor().has_settle());
  EXPECT_FALSE(m.collision().impactor().has_particles());
}

TEST(Convert, DemoSodIsTheDocumentedExample) {
  const auto doc = read_file(QDSTAR_EXAMPLES_DIR "/sod.json");
  ASSERT_FALSE(doc.empty());
  EXPECT_EQ(canonical_json(parse_scene_json(doc)), canonical_json(parse_scene_json(kDemoCases[0].json)));
  EXPECT_EQ(canonical_json(parse_scene_json(doc)), canonical_json(parse_scene_json(kSod)));
}

TEST(Convert, DocumentedExamplesLoad) {
  for (const char* name : {"sod", "sod_sph", "noh_2d", "noh_2d_sharp", "sedov_3d", "gresho_2d", "basalt_tube", "sod_3d_swift",
                           "collision", "qdstar_search", "sphere", "evrard"}) {
    SCOPED_TRACE(name);
    const auto text = read_file(std::string(QDSTAR_EXAMPLES_DIR "/") + name + ".json");
    ASSERT_FALSE(text.empty());
    EXPECT_NO_THROW(load_scene(text)) << name;
  }
  for (const auto& c : kDemoCases) EXPECT_NO_THROW(load_scene(c.json)) << c.name;
  const auto basalt = std::get<scene::ShockTube>(load_scene(read_file(QDSTAR_EXAMPLES_DIR "/basalt_tube.json")).problem);
  EXPECT_EQ(basalt.material, "basalt");
  EXPECT_DOUBLE_EQ(basalt.left.velocity, 2000);
}

}  // namespace
}  // namespace qdstar::server
