// qdstar engine: drivers of body scenes (physics.md section 5; docs/physics.md "Bodies and collisions").
//  settle      a lattice body remapped to the hydrostatic profile, relaxed with velocity damping for
//              five sound-crossing times (2R/c, c = sqrt(A/rho0)), the first half under raised gravity
//              (settle_schedule), cached by its parameters
//  collision   target at rest at the origin, impactor at first contact (centres R_t + R_p apart,
//              impact parameter b = (R_t + R_p) sin(angle)), both shifted to the centre-of-mass frame
//    phase 1   hydro (+ self-gravity where it matters) until the shock has decayed: t >= 2 t_c (t_c = 2R_t/c), the peak
//              pressure below 1% of its maximum or below 10x the target's central pressure, or the
//              outcome set (M_lr/M_t, escaping mass fraction and kinetic energy steady to 1% over one
//              t_c, so that a remnant that only rings does not hold the phase open); at most 6 t_c
//    phase 2   gravity only: fragments become point masses (the largest remnant one clump, the bound
//              core of each other friends-of-friends group one clump, the rest single particles) that
//              merge on contact; unbound, receding debris beyond 2 R_lr is dropped from the dynamics
//              (ballistic); steps of 0.05 sqrt(r/|a|); stops when M_lr changes by < 0.5% of M_t over
//              half a dynamical time 1/sqrt(G rho0), after at least one, at most ten
//  search      analysis::next_step() picks each impactor; bodies come from the cache
//  sphere      settle, then evolve undamped (the equilibrium test)
//  evrard      Evrard (1988) collapse, G = M = R = 1
#include "sim/bodies.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>

#include "analysis/evrard_reference.hpp"
#include "analysis/qdstar_search.hpp"
#include "analysis/remnant.hpp"
#include "analysis/scaling.hpp"
#include "core/error.hpp"
#include "neighbors/kdtree.hpp"
#include "scene/bodies.hpp"
#include "scene/builders.hpp"
#include "sim/simulation.hpp"
#include "sim/snapshot.hpp"

namespace qdstar::sim {

std::vector<SettleStage> settle_schedule(double central_pressure, double bulk_modulus) {
  const double k = std::clamp(0.01 * bulk_modulus / std::max(central_pressure, 1e-300), 1.0, 20.0);
  return {{k, 1.5}, {std::max(1.0, k / 4), 0.5}, {std::max(1.0, k / 10), 0.5}, {1, 2.5}};
}

const char* const kCollisionDriver = "collision/2";  // 2: history samples carry kinetic_energy_fraction

namespace {

using Clock = std::chrono::steady_clock;
/// Friends-of-friends link length in units of h_ij: 1.5 links lattice neighbours (HCP nearest-neighbour
/// distance 1.12 (m/rho)^(1/3) = 1.12 h at eta = 1) and material still in contact.
constexpr double kLink = 1.5;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

eos::Material material_of(const std::string& name) {
  eos::Material m;
  if (!eos::named_material(name, m)) throw InvalidInput("material", "unknown material '" + name + "'");
  return m;
}

double sound_speed(const eos::TillotsonParams& t) { return std::sqrt(t.A / t.rho0); }

/// Shared settings of a body scene.
struct Ctx {
  const scene::Scene& sc;
  Observer& obs;
  BodyCache& cache;
  double eta = 1;
  bool gravity = true;
  gravity::Options grav;
};

Extras extras_of(const Ctx& c) {
  Extras e;
  e.gravity = c.gravity;
  e.grav = c.grav;
  return e;
}

/// Specific energy on the reference isentrope of the cold Tillotson branch, u(mu) =
/// (1/rho0) int_0^mu (A m + B m^2)/(1 + m)^2 dm (du = P/rho^2 drho), J/kg: a compressed particle at
/// u = 0 would sit below it and cool to u < 0 as it relaxes.
double isentrope_energy(const eos::TillotsonParams& t, double mu) {
  if (mu <= 0) return 0;
  const int n = 64;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double m = (i + 0.5) * mu / n;
    s += (t.A * m + t.B * m * m) / ((1 + m) * (1 + m));
  }
  return s * mu / n / t.rho0;
}

/// n lattice points (HCP, nearest-neighbour distance from the particle mass and rho0) nearest the
/// centre, radii remapped by the smooth map that carries the uniform lattice's enclosed mass onto
/// the hydrostatic profile of radius R; u on the reference isentrope of the local compression.
Particles<3> lattice_body(const eos::TillotsonParams& t, double R, long n, double m_part, double eta, double G,
                          double& spacing) {
  const scene::Profile pr = scene::hydrostatic_profile(t, R, G);
  const double d = std::cbrt(std::sqrt(2.0) * m_part / t.rho0);
  spacing = d;
  auto pts = scene::hcp_ball(std::cbrt(3.0 * static_cast<double>(n) * m_part / (4 * std::numbers::pi * t.rho0)) + 3 * d, d);
  auto r2 = [](const scene::Point3& p) { return p[0] * p[0] + p[1] * p[1] + p[2] * p[2]; };
  std::stable_sort(pts.begin(), pts.end(), [&](const auto& a, const auto& b) { return r2(a) < r2(b); });
  if (static_cast<long>(pts.size()) < n) throw NumericalFailure("lattice too small for the body (internal)");
  pts.resize(static_cast<std::size_t>(n));
  Particles<3> p;
  const double total = static_cast<double>(n) * m_part;
  for (long k = 0; k < n; ++k) {
    auto x = pts[static_cast<std::size_t>(k)];
    const double r = std::sqrt(r2(x));
    double rho = t.rho0;
    if (r > 0 && n > 1) {
      // Enclosed mass of the uniform lattice (density rho0) -> the same fraction of the profile.
      const double f = std::min(1.0, 4.0 / 3.0 * std::numbers::pi * r * r * r * t.rho0 / total);
      const double rn = scene::radius_of_mass_fraction(pr, f);
      for (auto& c : x) c *= rn / r;
      const auto it = std::lower_bound(pr.r.begin(), pr.r.end(), rn);
      rho = pr.rho[std::min<std::size_t>(static_cast<std::size_t>(it - pr.r.begin()), pr.r.size() - 1)];
    }
    p.push({x[0], x[1], x[2]}, {0, 0, 0}, m_part, rho, isentrope_energy(t, rho / t.rho0 - 1), eta * d, 0);
  }
  return p;
}

std::string body_key(const Ctx& c, const std::string& material, double R, long n, double m_part) {
  std::ostringstream os;
  os.precision(12);
  const auto& s = c.sc.solver;
  os << material << "|R=" << R << "|n=" << n << "|m=" << m_part << "|eta=" << c.eta << "|scheme="
     << static_cast<int>(s.scheme) << "|order=" << s.order << "|interp=" << static_cast<int>(s.interpolation)
     << "|G=" << c.grav.G << "|grav=" << c.gravity << "|settle=2";
  return os.str();
}

/// A settled body from the cache, or built and settled (then stored). Bodies of fewer than 50
/// particles are not settled (their self-gravity is negligible against the lattice's stiffness).
std::shared_ptr<const SettledBody> settled_body(const Ctx& c, const std::string& material, double R, long n,
                                                double m_part, bool settle = true) {
  const std::string key = body_key(c, material, R, n, m_part) + (settle ? "" : "|unsettled");
  if (auto b = c.cache.find(key)) return b;
  const auto t0 = Clock::now();
  const eos::Material mat = material_of(material);
  auto body = std::make_shared<SettledBody>();
  body->radius = R;
  body->particle_mass = m_part;
  body->mass = m_part * static_cast<double>(n);
  body->central_pressure = scene::hydrostatic_profile(mat.till, R, c.grav.G).central_pressure();
  Particles<3> p = lattice_body(mat.till, R, n, m_part, c.eta, c.grav.G, body->spacing);
  if (n >= 50 && settle) {
    eos::MaterialTable mats;
    mats.add(mat);
    const double cs = sound_speed(mat.till), t_cross = 2 * R / cs;
    const auto stages = settle_schedule(body->central_pressure, mat.till.A);
    double t_total = 0;
    for (const SettleStage& st : stages) t_total += st.crossing_times * t_cross;
    for (const SettleStage& st : stages) {
      // Each stage its own simulation (gravity is fixed at construction); velocities carry over.
      Extras ex = extras_of(c);
      ex.damping_time = R / cs;
      ex.grav.G *= st.gravity_factor;
      Simulation<3> sim(std::move(p), Domain<3>{}, mats, c.sc.solver, c.eta, ex);
      sim.initialise();
      const double t_stage = st.crossing_times * t_cross, t_before = body->settle_time;
      while (sim.time() < t_stage * (1 - 1e-12)) {
        const double dt = sim.step(t_stage - sim.time(), 1e-9 * t_stage);
        c.obs.on_progress(Progress{body->settle_steps + sim.steps(), t_before + sim.time(), dt, t_total, 0.0,
                                   since(t0), "settle"});
        if (c.obs.should_stop()) throw NumericalFailure("cancelled while settling a body");
      }
      p = sim.particles();
      body->settle_time += sim.time();
      body->settle_steps += sim.steps();
    }
  }
  for (int k = 0; k < 3; ++k) { std::fill(p.v[k].begin(), p.v[k].end(), 0.0); std::fill(p.a[k].begin(), p.a[k].end(), 0.0); }
  body->particles = std::move(p);
  body->settle_wall = since(t0);
  c.cache.store(key, body);
  return body;
}

/// Target of a scene: count from the scene, particle mass from the hydrostatic mass.
std::shared_ptr<const SettledBody> target_body(const Ctx& c, const scene::Body& b) {
  const eos::Material mat = material_of(b.material);
  const double M = scene::hydrostatic_profile(mat.till, b.radius, c.grav.G).total_mass();
  return settled_body(c, b.material, b.radius, b.particles, M / b.particles, b.settle);
}

/// Impactor of n particles of mass m_part: its radius from the hydrostatic profile.
std::shared_ptr<const SettledBody> impactor_body(const Ctx& c, const std::string& material, long n, double m_part,
                                                 bool settle) {
  const eos::Material mat = material_of(material);
  const double M = static_cast<double>(n) * m_part;
  double R = std::cbrt(3 * M / (4 * std::numbers::pi * mat.till.rho0));
  for (int it = 0; it < 3; ++it) {
    const double Mp = scene::hydrostatic_profile(mat.till, R, c.grav.G, 200).total_mass();
    R *= std::cbrt(M / Mp);
  }
  return settled_body(c, material, R, n, m_part, settle);
}

double vapour_fraction(const Particles<3>& p, const eos::MaterialTable& mats) {
  double mv = 0, mt = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& t = mats[p.mat[i]].till;
    const double f = std::clamp((p.u[i] - t.u_iv) / (t.u_cv - t.u_iv), 0.0, 1.0);
    mv += p.m[i] * f;
    mt += p.m[i];
  }
  return mv / mt;
}

/// Point masses of the gravity-only phase (radius: contact distance; softening radius / 3).
struct Clumps {
  Particles<3> p;            ///< x, v, m; h = radius (m)
  std::vector<std::uint8_t> active;
};

analysis::RemnantStats clump_stats(const Clumps& c, const analysis::RemnantOptions& ro) {
  Particles<3> q = c.p;
  for (auto& h : q.h) h /= 3;
  analysis::RemnantOptions o = ro;
  o.seed_heaviest = true;
  return analysis::remnant_stats(q, o);
}

Clumps make_clumps(const Particles<3>& p, const analysis::RemnantStats& st, const analysis::RemnantOptions& ro) {
  // Largest remnant: id 0. Others: friends-of-friends among the rest; of each group only its
  // gravitationally bound core (the iterative binding test on the group's own particles) becomes one
  // clump, and every other member stays a single particle. A whole group taken as bound, or a bound
  // core with the group's unbound spray around it, would make a clump spanning the debris cloud that
  // touches, and merges with, the largest remnant.
  const std::size_t n = p.size();
  std::vector<std::uint32_t> id(n, 0);
  Particles<3> rest;
  std::vector<std::size_t> rest_index;
  for (std::size_t i = 0; i < n; ++i)
    if (!st.in_largest[i]) {
      rest.push(p.pos(i), p.vel(i), p.m[i], p.rho[i], p.u[i], p.h[i], p.mat[i]);
      rest_index.push_back(i);
    }
  std::uint32_t next = 1;
  if (rest.size() > 0) {
    const auto fr = analysis::find_fragments(rest, ro.link);
    std::vector<std::vector<std::size_t>> members(fr.mass.size());
    for (std::size_t r = 0; r < rest.size(); ++r) members[fr.id[r]].push_back(r);
    for (const auto& mem : members) {
      if (mem.size() < 2) {
        for (auto r : mem) id[rest_index[r]] = next++;
        continue;
      }
      Particles<3> g;
      for (auto r : mem) g.push(rest.pos(r), rest.vel(r), rest.m[r], rest.rho[r], rest.u[r], rest.h[r], rest.mat[r]);
      const auto core = analysis::remnant_stats(g, ro).in_largest;
      const std::uint32_t core_id = next++;
      for (std::size_t k = 0; k < mem.size(); ++k) id[rest_index[mem[k]]] = core[k] ? core_id : next++;
    }
  }
  const auto cl = analysis::clumps(p, id);
  Clumps out;
  for (const auto& c : cl) {
    if (c.m <= 0) continue;
    out.p.push({c.x[0], c.x[1], c.x[2]}, {c.v[0], c.v[1], c.v[2]}, c.m, 0, 0, std::max(c.radius, 1e-3), 0);
    out.active.push_back(1);
  }
  return out;
}

/// Gravity field on the active clumps (softening radius/3); inactive ones feel nothing.
void clump_gravity(const Clumps& c, const gravity::Options& go, gravity::Field& f) {
  gravity::PointSet s;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < c.p.size(); ++i)
    if (c.active[i]) {
      for (int k = 0; k < 3; ++k) s.x[k].push_back(c.p.x[k][i]);
      s.m.push_back(c.p.m[i]);
      s.h.push_back(c.p.h[i] / 3);
      idx.push_back(i);
    }
  gravity::Tree t;
  t.build(s, go.leaf_size);
  gravity::Field fs;
  t.field_at_sources(go, fs);
  for (auto& a : f.a) a.assign(c.p.size(), 0.0);
  f.phi.assign(c.p.size(), 0.0);
  for (std::size_t s2 = 0; s2 < idx.size(); ++s2) {
    for (int k = 0; k < 3; ++k) f.a[k][idx[s2]] = fs.a[k][s2];
    f.phi[idx[s2]] = fs.phi[s2];
  }
}

/// Merge active clumps that touch (|x_i - x_j| < r_i + r_j) and are bound to each other at contact
/// (v_rel^2 / 2 < G (m_i + m_j) / (r_i + r_j)); faster pairs pass through. Mass and momentum are
/// conserved; the radius becomes cbrt(r_i^3 + r_j^3). Returns the number of merges.
int merge_touching(Clumps& c, double G) {
  const std::size_t n = c.p.size();
  neighbors::KdTree<3> tree;
  tree.build(c.p, Domain<3>{}, c.p.h);
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t i) { while (parent[i] != i) i = parent[i] = parent[parent[i]]; return i; };
  int merges = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!c.active[i]) continue;
    tree.query(c.p.pos(i), c.p.h[i], true, [&](std::size_t j, double r2) {
      if (j == i || !c.active[j]) return;
      const double rr = c.p.h[i] + c.p.h[j];
      if (r2 >= rr * rr) return;
      double v2 = 0;
      for (int k = 0; k < 3; ++k) v2 += (c.p.v[k][i] - c.p.v[k][j]) * (c.p.v[k][i] - c.p.v[k][j]);
      if (0.5 * v2 >= G * (c.p.m[i] + c.p.m[j]) / rr) return;
      const auto a = find(i), b = find(j);
      if (a != b) { parent[std::max(a, b)] = std::min(a, b); ++merges; }
    });
  }
  if (merges == 0) return 0;
  Clumps out;
  std::vector<std::size_t> slot(n, n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = find(i);
    if (slot[r] == n) {
      slot[r] = out.p.size();
      out.p.push({0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0, 0);
      out.active.push_back(c.active[i]);
    }
    const auto o = slot[r];
    const double m0 = out.p.m[o], m1 = c.p.m[i], M = m0 + m1;
    for (int k = 0; k < 3; ++k) {
      out.p.x[k][o] = (m0 * out.p.x[k][o] + m1 * c.p.x[k][i]) / M;
      out.p.v[k][o] = (m0 * out.p.v[k][o] + m1 * c.p.v[k][i]) / M;
    }
    out.p.m[o] = M;
    out.p.h[o] = std::cbrt(out.p.h[o] * out.p.h[o] * out.p.h[o] + c.p.h[i] * c.p.h[i] * c.p.h[i]);
  }
  c = std::move(out);
  return merges;
}

struct CollisionRun {
  Result r;
  double q = 0, q_r = 0, lr_fraction = 0, lr_fraction_total = 0, second_fraction = 0;
  double target_mass = 0, impactor_mass = 0;
  long impactor_particles = 0;
  double settle_wall = 0, hydro_wall = 0, gravity_wall = 0, analysis_wall = 0;
};

/// ke: kinetic energy in the centre-of-mass frame over the energy scale of the run.
void add_sample(Result& r, double t, const char* phase, const analysis::RemnantStats& st, double Mt, double vap,
                double ke) {
  r.history.push_back({{"t", t},
                       {"kinetic_energy_fraction", ke},
                       {"phase", phase[0] == 'h' ? 1.0 : 2.0},
                       {"largest_remnant_mass_fraction", st.largest_mass / Mt},
                       {"second_remnant_mass_fraction", st.second_mass / Mt},
                       {"escaping_mass_fraction", st.escaping_mass / Mt},
                       {"fragments", static_cast<double>(st.fragments)},
                       {"vaporised_mass_fraction", vap}});
}

double clump_kinetic_energy(const Clumps& c) {
  double e = 0;
  for (std::size_t i = 0; i < c.p.size(); ++i)
    e += 0.5 * c.p.m[i] * (c.p.v[0][i] * c.p.v[0][i] + c.p.v[1][i] * c.p.v[1][i] + c.p.v[2][i] * c.p.v[2][i]);
  return e;
}

/// The hydro phase's outcome is set: over the hydro samples of the last `window` seconds (at least
/// `min_samples` of them), M_lr/M_t and the escaping mass fraction each moved by less than `tol`, and
/// the kinetic energy by less than `tol` of its mean. Pressure that merely rings in the remnant
/// moves none of them.
bool outcome_steady(const std::vector<std::map<std::string, double>>& h, double t, double window, double tol,
                    std::size_t min_samples) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, ke_sum = 0;
  std::size_t n = 0;
  const char* keys[3] = {"largest_remnant_mass_fraction", "escaping_mass_fraction", "kinetic_energy_fraction"};
  for (const auto& s : h) {
    if (s.at("phase") != 1.0 || s.at("t") < t - window * (1 + 1e-9)) continue;
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], s.at(keys[k])); hi[k] = std::max(hi[k], s.at(keys[k])); }
    ke_sum += s.at(keys[2]);
    ++n;
  }
  if (n < min_samples) return false;
  return hi[0] - lo[0] < tol && hi[1] - lo[1] < tol && hi[2] - lo[2] < tol * ke_sum / static_cast<double>(n);
}


CollisionRun run_collision(const Ctx& c, const scene::Collision& col, const Checkpoint* resume = nullptr) {
  CollisionRun out;
  Result& r = out.r;
  const auto t0 = Clock::now();
  const eos::Material mt = material_of(col.target.material);
  const std::string imp_mat = col.impactor.material.empty() ? col.target.material : col.impactor.material;
  const eos::Material mi = material_of(imp_mat);
  const auto tb = target_body(c, col.target);
  const double Mt = tb->mass, m_part = tb->particle_mass;
  const double Mp_wanted = col.mass_ratio > 0 ? col.mass_ratio * Mt
                                              : 4.0 / 3.0 * std::numbers::pi * std::pow(col.impactor.radius, 3) * mi.till.rho0;
  const long np = std::max(1L, std::lround(Mp_wanted / m_part));
  const auto ib = impactor_body(c, imp_mat, np, m_part, col.impactor.settle);
  out.settle_wall = since(t0);
  const double Mp = ib->mass, Mtot = Mt + Mp, mu = Mp * Mt / Mtot, v = col.speed;
  out.target_mass = Mt;
  out.impactor_mass = Mp;
  out.impactor_particles = np;
  out.q = 0.5 * Mp * v * v / Mt;
  out.q_r = 0.5 * mu * v * v / Mtot;
  const double angle = col.angle_degrees * std::numbers::pi / 180;
  const double dist = tb->radius + ib->radius, bimp = dist * std::sin(angle);

  eos::MaterialTable mats;
  const auto id_t = mats.add(mt);
  const auto id_i = imp_mat == col.target.material ? id_t : mats.add(mi);
  Particles<3> p = tb->particles;
  for (auto& m : p.mat) m = id_t;
  const Particles<3>& q = ib->particles;
  const double xi = -dist * std::cos(angle);
  for (std::size_t i = 0; i < q.size(); ++i)
    p.push({q.x[0][i] + xi, q.x[1][i] + bimp, q.x[2][i]}, {v, 0, 0}, q.m[i], q.rho[i], q.u[i], q.h[i], id_i);
  // Centre-of-mass frame.
  for (int k = 0; k < 3; ++k) {
    double s = 0, sv = 0;
    for (std::size_t i = 0; i < p.size(); ++i) { s += p.m[i] * p.x[k][i]; sv += p.m[i] * p.v[k][i]; }
    for (std::size_t i = 0; i < p.size(); ++i) { p.x[k][i] -= s / Mtot; p.v[k][i] -= sv / Mtot; }
  }
  for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = i;
  r.particles = static_cast<std::int64_t>(p.size());

  Extras ex = extras_of(c);
  ex.h_max = 3 * c.eta * tb->spacing;
  const double cs = sound_speed(mt.till), t_cross = 2 * tb->radius / cs;
  const double t_dyn = 1 / std::sqrt(c.grav.G * mt.till.rho0);
  const double t_min = 2 * t_cross, t_max = 6 * t_cross;
  const double t_end = c.sc.t_end_given ? c.sc.t_end : std::numeric_limits<double>::infinity();
  // Self-gravity in the hydro phase only where it matters: the target's surface gravity changes a
  // velocity by g t_max = 6 v_esc/c of the escape speed over the longest hydro phase (t_max = 6 t_c).
  // Below kHydroGravity (R < ~17 km for basalt), and for impacts faster than 10 v_esc (not a merger
  // or a graze that gravity holds together), the phase runs without it (physics.self_gravity = ON
  // keeps it). The binding analysis and the gravity-only phase always use gravity.
  constexpr double kHydroGravity = 0.03;
  const double v_esc = std::sqrt(2 * c.grav.G * Mt / tb->radius), g_effect = 6 * v_esc / cs;
  ex.gravity = c.gravity && (g_effect >= kHydroGravity || col.speed < 10 * v_esc ||
                             c.sc.physics.self_gravity == scene::Physics::Gravity::kOn);
  r.physics.push_back(std::string("self-gravity: ") + (c.gravity ? "on" : "off (physics.self_gravity = OFF)") +
                      " (tree, theta " + fmt(c.grav.theta) + ", relative criterion " + fmt(c.grav.alpha) +
                      ", kernel softening); escape speed of the target " + fmt(v_esc) + " m/s; in the hydro phase " +
                      (ex.gravity ? "on" : "off") + " (gravity changes velocities by " + fmt(100 * g_effect, 2) +
                      "% of the escape speed over 6 crossing times, off below " + fmt(100 * kHydroGravity, 2) +
                      "% if the impact is faster than 10 escape speeds)");
  const double boost = settle_schedule(tb->central_pressure, material_of(col.target.material).till.A)[0].gravity_factor;
  r.physics.push_back("bodies: target " + std::to_string(tb->particles.size()) + " particles (R = " + fmt(tb->radius) +
                      " m), impactor " + std::to_string(np) + " particles (R = " + fmt(ib->radius, 4) +
                      " m), equal particle mass " + fmt(m_part) + " kg; settled " +
                      (tb->settle_time > 0 ? "for 5 sound-crossing times with damping, " +
                                                 (boost > 1 ? "the first 2.5 under gravity raised " + fmt(boost, 3) +
                                                                  "-fold and stepped down (settle_schedule)"
                                                            : std::string("all under the true gravity"))
                                           : col.target.settle ? "no (too few particles)" : "no (settle = false)"));
  r.physics.push_back("set-up: first contact, centres " + fmt(dist) + " m apart, impact parameter " + fmt(bimp) +
                      " m, centre-of-mass frame");

  const analysis::RemnantOptions ro{c.grav.G, kLink, c.grav.theta, 100, false};
  double ta = 0;
  auto stats_now = [&](const Particles<3>& pp) {
    const auto a0 = Clock::now();
    auto st = analysis::remnant_stats(pp, ro);
    ta += since(a0);
    return st;
  };

  // Phase 1: hydro + gravity. A checkpoint holds the simulation (in phase 2: as the hydro phase
  // left it) and the drivers' loop state; a resumed run continues in the phase it was written in.
  const auto th0 = Clock::now();
  Simulation<3> sim(std::move(p), Domain<3>{}, mats, c.sc.solver, c.eta, ex);
  double p_peak = 0, vap_peak = 0, next_sample = 0, e_scale = 0, wall_before = 0, hydro_before = 0;
  std::string hydro_end;
  const double p_static = tb->central_pressure;
  std::size_t detached_max = 0;
  int phase = 1;
  if (resume) {
    if (resume->driver != kCollisionDriver)
      throw NumericalFailure("checkpoint of another kind (" + resume->driver + ") for a collision");
    sim.restore(*resume, "sim.");
    const auto S = [&](const char* k) { return checkpoint_scalar(*resume, k); };
    phase = static_cast<int>(S("phase"));
    p_peak = S("p_peak"); vap_peak = S("vap_peak"); next_sample = S("next_sample"); e_scale = S("e_scale");
    detached_max = static_cast<std::size_t>(S("detached_max")); wall_before = S("wall_seconds");
    hydro_before = S("hydro_seconds"); ta = S("analysis_seconds");
    if (const auto it = resume->strings.find("hydro_end"); it != resume->strings.end()) hydro_end = it->second;
    r.history = resume->history;
  } else {
    sim.initialise();
    e_scale = sim.kinetic_energy() + std::abs(sim.potential_energy()) + sim.internal_energy();
    sim.set_energy_scale(e_scale);
    c.obs.on_snapshot(make_snapshot(sim));
  }
  // The loop state every checkpoint carries; phase 2 adds its own.
  auto checkpoint_base = [&](int ph) {
    Checkpoint cp;
    cp.driver = kCollisionDriver;
    cp.scalars = {{"phase", ph}, {"p_peak", p_peak}, {"vap_peak", vap_peak}, {"next_sample", next_sample},
                  {"e_scale", e_scale}, {"detached_max", static_cast<double>(detached_max)},
                  {"wall_seconds", wall_before + since(t0)},
                  {"hydro_seconds", ph == 1 ? hydro_before + since(th0) : hydro_before},
                  {"analysis_seconds", ta}};
    sim.save(cp, "sim.");
    cp.strings["hydro_end"] = hydro_end;
    cp.history = r.history;
    return cp;
  };
  try {
    for (; phase == 1;) {
      const auto& pp = sim.particles();
      double pmax = 0;
      for (std::size_t i = 0; i < pp.size(); ++i) if (pp.h[i] < ex.h_max) pmax = std::max(pmax, pp.p[i]);
      p_peak = std::max(p_peak, pmax);
      detached_max = std::max(detached_max, sim.detached());
      const double t = sim.time();
      if (t >= next_sample) {
        const double vap = vapour_fraction(pp, mats);
        vap_peak = std::max(vap_peak, vap);
        add_sample(r, t, "hydro", stats_now(pp), Mt, vap, sim.kinetic_energy() / e_scale);
        next_sample += 0.25 * t_cross;
      }
      if (t >= t_end * (1 - 1e-12)) { hydro_end = "t_end reached"; break; }
      if (t >= t_min && pmax < 0.01 * p_peak) { hydro_end = "peak pressure below 1% of its maximum"; break; }
      if (t >= t_min && pmax < 10 * p_static) { hydro_end = "peak pressure below 10x the central pressure"; break; }
      if (t >= t_min && outcome_steady(r.history, t, t_cross, 0.01, 4)) {
        hydro_end = "outcome set: M_lr/M_t, escaping mass and kinetic energy steady to 1% over one crossing time";
        break;
      }
      if (t >= t_max) { hydro_end = "6 crossing times (pressure had not decayed)"; break; }
      const double dt = sim.step(std::min(t_end, t_max) - t, 1e-9 * t_cross);
      c.obs.on_progress(Progress{sim.steps(), sim.time(), dt, std::isfinite(t_end) ? t_end : t_max,
                                 sim.energy_relative_error(), wall_before + since(t0), "hydro",
                                 r.history.empty() ? -1.0 : r.history.back()["largest_remnant_mass_fraction"]});
      if (c.obs.want_checkpoint()) c.obs.on_checkpoint(checkpoint_base(1));
      if (c.obs.should_stop()) throw NumericalFailure("cancelled at t = " + fmt(sim.time()) + " s");
    }
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
    record_end(r, sim);
    r.wall_seconds = since(t0);
    return out;
  }
  out.hydro_wall = phase == 1 ? hydro_before + since(th0) : hydro_before;
  hydro_before = out.hydro_wall;
  const bool resumed_in_phase2 = phase == 2;
  if (!resumed_in_phase2) c.obs.on_snapshot(make_snapshot(sim));
  r.steps = sim.steps();
  r.energy_relative_error = sim.energy_relative_error();
  const double t_hydro = sim.time();
  r.physics.push_back("hydro phase: 0 to " + fmt(t_hydro) + " s (" + fmt(t_hydro / t_cross) +
                      " crossing times 2R/c), ended: " + hydro_end + "; peak pressure " + fmt(p_peak) + " Pa");
  r.physics.push_back("detached particles (h at h_max = " + fmt(ex.h_max) + " m, no hydro neighbours): at most " +
                      std::to_string(detached_max));
  const Particles<3>& pe = sim.particles();
  const double vap_end = vapour_fraction(pe, mats);
  auto st = resumed_in_phase2 ? analysis::RemnantStats{} : stats_now(pe);
  if (!resumed_in_phase2) add_sample(r, t_hydro, "hydro", st, Mt, vap_end, sim.kinetic_energy() / e_scale);

  // Phase 2: gravity only.
  const auto tg0 = Clock::now();
  double t = t_hydro;
  int merges = 0, nb_steps = 0;
  std::size_t dropped = 0;
  bool converged = false;
  if (t < t_end && c.gravity) {
    Clumps cl;
    std::size_t clumps0 = 0;
    gravity::Field f;
    const double t_stop = std::min(t_end, t_hydro + 10 * t_dyn);
    double next_an = t + 0.05 * t_dyn;
    std::vector<std::pair<double, double>> mlr;
    if (resumed_in_phase2) {
      const auto S = [&](const char* k) { return checkpoint_scalar(*resume, k); };
      cl.p = restore_particles<3>(*resume, "clumps.");
      const auto& act = resume->ints.at("clumps.active");
      cl.active.assign(act.begin(), act.end());
      for (int k = 0; k < 3; ++k) f.a[k] = resume->arrays.at("field.a" + std::to_string(k));
      f.phi = resume->arrays.at("field.phi");
      if (cl.active.size() != cl.p.size() || f.phi.size() != cl.p.size())
        throw NumericalFailure("checkpoint: clump arrays of different lengths");
      const auto& mt_ = resume->arrays.at("mlr.t");
      const auto& mm_ = resume->arrays.at("mlr.m");
      for (std::size_t i = 0; i < mt_.size() && i < mm_.size(); ++i) mlr.emplace_back(mt_[i], mm_[i]);
      t = S("t2"); next_an = S("next_an"); clumps0 = static_cast<std::size_t>(S("clumps0"));
      merges = static_cast<int>(S("merges")); nb_steps = static_cast<int>(S("nb_steps"));
      dropped = static_cast<std::size_t>(S("dropped"));
      out.gravity_wall = S("gravity_seconds");
      st = clump_stats(cl, ro);
    } else {
      cl = make_clumps(pe, st, ro);
      clumps0 = cl.p.size();
      mlr.emplace_back(t, st.largest_mass);
      merges += merge_touching(cl, c.grav.G);
      clump_gravity(cl, c.grav, f);
    }
    const double gravity_before = out.gravity_wall;
    while (t < t_stop * (1 - 1e-12)) {
      // Largest clump: reference for the collision guard and the drop test.
      std::size_t lr = 0;
      for (std::size_t i = 0; i < cl.p.size(); ++i) if (cl.p.m[i] > cl.p.m[lr]) lr = i;
      double dt = std::min({0.02 * t_dyn, next_an - t, t_stop - t});
      for (std::size_t i = 0; i < cl.p.size(); ++i) {
        if (!cl.active[i]) continue;
        const double a = std::sqrt(f.a[0][i] * f.a[0][i] + f.a[1][i] * f.a[1][i] + f.a[2][i] * f.a[2][i]);
        if (a > 0) dt = std::min(dt, 0.05 * std::sqrt(cl.p.h[i] / a));
        if (i == lr) continue;
        double dv2 = 0;
        for (int k = 0; k < 3; ++k) dv2 += std::pow(cl.p.v[k][i] - cl.p.v[k][lr], 2);
        if (dv2 > 0) dt = std::min(dt, 0.3 * cl.p.h[i] / std::sqrt(dv2));
      }
      dt = std::max(dt, 1e-9 * t_dyn);
      // Kick-drift-kick; dropped clumps drift.
      for (std::size_t i = 0; i < cl.p.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          cl.p.v[k][i] += 0.5 * dt * f.a[k][i];
          cl.p.x[k][i] += dt * cl.p.v[k][i];
        }
      merges += merge_touching(cl, c.grav.G);
      clump_gravity(cl, c.grav, f);
      for (std::size_t i = 0; i < cl.p.size(); ++i)
        for (int k = 0; k < 3; ++k) cl.p.v[k][i] += 0.5 * dt * f.a[k][i];
      t += dt;
      ++nb_steps;
      if (t >= next_an * (1 - 1e-12) || t >= t_stop * (1 - 1e-12)) {
        next_an = t + 0.05 * t_dyn;
        const auto a0 = Clock::now();
        st = clump_stats(cl, ro);
        ta += since(a0);
        add_sample(r, t, "gravity", st, Mt, vap_end, clump_kinetic_energy(cl) / e_scale);
        mlr.emplace_back(t, st.largest_mass);
        // Drop unbound, receding debris beyond 2 R_lr from the dynamics.
        std::size_t big = 0;
        for (std::size_t i = 0; i < cl.p.size(); ++i) if (cl.p.m[i] > cl.p.m[big]) big = i;
        for (std::size_t i = 0; i < cl.p.size(); ++i) {
          if (!cl.active[i] || i == big) continue;
          double d2 = 0, rv = 0, v2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double dx = cl.p.x[k][i] - cl.p.x[k][big], dv = cl.p.v[k][i] - cl.p.v[k][big];
            d2 += dx * dx; rv += dx * dv; v2 += dv * dv;
          }
          const double e = 0.5 * v2 - c.grav.G * (cl.p.m[i] + cl.p.m[big]) / std::sqrt(d2);
          if (e > 0 && rv > 0 && std::sqrt(d2) > 2 * cl.p.h[big]) { cl.active[i] = 0; ++dropped; }
        }
        // Converged: M_lr steady to 0.5% of M_t over the last half dynamical time, after one.
        if (t - t_hydro >= t_dyn) {
          double lo = st.largest_mass, hi = st.largest_mass;
          for (const auto& [tt, m] : mlr)
            if (tt >= t - 0.5 * t_dyn) { lo = std::min(lo, m); hi = std::max(hi, m); }
          if (hi - lo < 0.005 * Mt) { converged = true; break; }
        }
        c.obs.on_progress(Progress{sim.steps() + nb_steps, t, dt, t_stop, sim.energy_relative_error(),
                                   wall_before + since(t0), "gravity", st.largest_mass / Mt});
        if (c.obs.want_checkpoint()) {
          Checkpoint cp = checkpoint_base(2);
          save_particles(cl.p, "clumps.", cp);
          cp.ints["clumps.active"].assign(cl.active.begin(), cl.active.end());
          for (int k = 0; k < 3; ++k) cp.arrays["field.a" + std::to_string(k)] = f.a[k];
          cp.arrays["field.phi"] = f.phi;
          std::vector<double> mt_, mm_;
          for (const auto& [tt, m] : mlr) { mt_.push_back(tt); mm_.push_back(m); }
          cp.arrays["mlr.t"] = mt_;
          cp.arrays["mlr.m"] = mm_;
          cp.scalars.insert({{"t2", t}, {"next_an", next_an}, {"clumps0", static_cast<double>(clumps0)},
                             {"merges", merges}, {"nb_steps", nb_steps}, {"dropped", static_cast<double>(dropped)},
                             {"gravity_seconds", gravity_before + since(tg0)}});
          c.obs.on_checkpoint(cp);
        }
        if (c.obs.should_stop()) { r.ok = false; r.error = "cancelled at t = " + fmt(t) + " s"; return out; }
      }
    }
    r.physics.push_back("gravity-only phase: " + fmt(t_hydro) + " to " + fmt(t) + " s (" + fmt((t - t_hydro) / t_dyn) +
                        " dynamical times 1/sqrt(G rho0) = " + fmt(t_dyn) + " s), " + std::to_string(clumps0) +
                        " point masses at hand-off, " + std::to_string(merges) + " mergers, " + std::to_string(dropped) +
                        " unbound receding clumps dropped, " + std::to_string(nb_steps) + " steps; M_lr " +
                        (converged ? "converged" : "not converged by the end"));
  } else {
    r.physics.push_back(std::string("gravity-only phase: none (") + (c.gravity ? "t_end reached in the hydro phase" : "self-gravity off") + ")");
    converged = false;
  }
  out.gravity_wall += since(tg0);
  out.analysis_wall = ta;
  r.ok = true;
  r.t_end = t;
  out.lr_fraction = st.largest_mass / Mt;
  out.lr_fraction_total = st.largest_mass / Mtot;
  out.second_fraction = st.second_mass / Mt;
  r.fields["largest_remnant_mass_fraction"] = out.lr_fraction;
  r.fields["largest_remnant_mass_fraction_total"] = out.lr_fraction_total;
  r.fields["second_remnant_mass_fraction"] = out.second_fraction;
  r.fields["specific_impact_energy"] = out.q;
  r.fields["reduced_specific_impact_energy"] = out.q_r;
  r.fields["escaping_mass_fraction"] = st.escaping_mass / Mt;
  r.fields["vaporised_mass_fraction"] = vap_end;
  r.fields["fragments"] = static_cast<double>(st.fragments);
  r.fields["target_mass"] = Mt;
  r.fields["impactor_mass"] = Mp;
  r.fields["impactor_particles"] = static_cast<double>(np);
  r.fields["impactor_radius"] = ib->radius;
  r.fields["largest_remnant_converged"] = converged ? 1 : 0;
  r.metrics["vaporised_mass_fraction_peak"] = vap_peak;
  r.metrics["hydro_end_time"] = t_hydro;
  r.metrics["peak_pressure"] = p_peak;
  r.metrics["settle_seconds"] = out.settle_wall;
  r.metrics["hydro_seconds"] = out.hydro_wall;
  r.metrics["gravity_seconds"] = out.gravity_wall;
  r.metrics["analysis_seconds"] = out.analysis_wall;
  r.metrics["cold_floor_energy"] = sim.floor_energy();
  r.fields["cold_floor_energy_fraction"] = sim.floor_energy() / e_scale;
  r.physics.push_back("cold-state floor: " + fmt(100 * sim.floor_energy() / e_scale, 2) +
                      "% of the energy scale added where u would fall below 0 (docs/physics.md section 6)");
  r.wall_seconds = wall_before + since(t0);
  return out;
}

}  // namespace

SearchPlan search_plan(const scene::Scene& sc) {
  const auto& qs = std::get<scene::QdstarSearch>(sc.problem);
  const eos::Material mt = material_of(qs.target.material);
  const double G = gravity::Options{}.G;
  const double Mt = scene::hydrostatic_profile(mt.till, qs.target.radius, G).total_mass();
  const double v = qs.speed, angle = qs.angle_degrees * std::numbers::pi / 180;
  SearchPlan plan;
  plan.spec.target_mass = Mt;
  plan.spec.speed = v;
  plan.spec.q_quantum = 0.5 * (Mt / qs.target.particles) * v * v / Mt;
  plan.ls12_c19 = analysis::ls12_qdstar_target(qs.target.radius, mt.till.rho0, v, angle, 1.9, 0.36);
  plan.ls12_c5 = analysis::ls12_qdstar_target(qs.target.radius, mt.till.rho0, v, angle, 5.0, 0.37);
  plan.spec.q_guess = plan.ls12_c5;
  plan.spec.max_runs = qs.max_runs;
  plan.rho0 = mt.till.rho0;
  plan.first_line = "Q_D* search: first trial at the Leinhardt & Stewart (2012) c* = 5 prediction " +
                    fmt(plan.ls12_c5) + " J/kg; impactors of whole particles (Q quantum " +
                    fmt(plan.spec.q_quantum) + " J/kg)";
  return plan;
}

scene::Scene search_trial(const scene::Scene& sc, double q) {
  const auto& qs = std::get<scene::QdstarSearch>(sc.problem);
  scene::Scene out = sc;
  scene::Collision col;
  col.target = qs.target;
  col.impactor.material = qs.impactor_material.empty() ? qs.target.material : qs.impactor_material;
  col.mass_ratio = 2 * q / (qs.speed * qs.speed);  // M_p / M_t from Q = M_p v^2 / (2 M_t)
  col.speed = qs.speed;
  col.angle_degrees = qs.angle_degrees;
  out.problem = col;
  return out;
}

analysis::Trial trial_of(const std::map<std::string, double>& f, bool ok) {
  auto get = [&](const char* k) { const auto it = f.find(k); return it == f.end() ? 0.0 : it->second; };
  return {get("specific_impact_energy"), get("reduced_specific_impact_energy"), get("largest_remnant_mass_fraction"),
          get("largest_remnant_mass_fraction_total"), ok};
}

std::map<std::string, double> trial_record(const Result& r) {
  auto get = [&](const char* k) { const auto it = r.fields.find(k); return it == r.fields.end() ? 0.0 : it->second; };
  return {{"q", get("specific_impact_energy")}, {"q_r", get("reduced_specific_impact_energy")},
          {"largest_remnant_mass_fraction", get("largest_remnant_mass_fraction")},
          {"largest_remnant_mass_fraction_total", get("largest_remnant_mass_fraction_total")},
          {"second_remnant_mass_fraction", get("second_remnant_mass_fraction")},
          {"impactor_particles", get("impactor_particles")}, {"ok", r.ok ? 1.0 : 0.0},
          {"wall_seconds", r.wall_seconds}, {"energy_relative_error", r.energy_relative_error}};
}

void search_fields(const SearchPlan& plan, const analysis::Decision& d, std::size_t runs, Result& r) {
  const auto& e = d.estimate;
  r.physics.push_back("Q_D* search: " + d.reason);
  // A resolution-limited search (no whole-particle impactor left where the next run should be)
  // completes with the estimate of its runs (analysis::next_step: the window fit, else the bracket),
  // marked as such; any other stop without an estimate fails.
  const bool limited = d.kind == analysis::Decision::Kind::kFailed &&
                       d.reason.find("resolution-limited") != std::string::npos && std::isfinite(e.qdstar) && e.qdstar > 0;
  r.ok = d.kind == analysis::Decision::Kind::kDone || limited;
  if (!r.ok) r.error = "Q_D* search failed: " + d.reason;
  r.fields["resolution_limited"] = limited ? 1 : 0;
  r.fields["qdstar"] = e.qdstar;
  r.fields["qdstar_uncertainty"] = e.qdstar_uncertainty;
  r.fields["q_rd_star"] = e.q_rd_star;
  r.fields["q_rd_star_uncertainty"] = e.q_rd_star_uncertainty;
  r.fields["qdstar_log_fit"] = e.qdstar_log_fit;
  r.fields["target_mass"] = plan.spec.target_mass;
  r.metrics["ls12_qdstar_c1.9"] = plan.ls12_c19;
  r.metrics["ls12_qdstar_c5"] = plan.ls12_c5;
  r.metrics["runs"] = static_cast<double>(runs);
}

namespace {

Result run_search(const Ctx& c, const scene::QdstarSearch& qs) {
  Result r;
  const auto t0 = Clock::now();
  const auto tb = target_body(c, qs.target);  // settled before the first trial, timed as settling
  const SearchPlan plan = search_plan(c.sc);
  const analysis::SearchSpec& spec = plan.spec;
  std::vector<analysis::Trial> trials;
  double settle = since(t0), hydro = 0, grav = 0, ana = 0;
  r.physics.push_back(plan.first_line);
  analysis::Decision d;
  for (;;) {
    d = analysis::next_step(spec, trials);
    if (d.kind != analysis::Decision::Kind::kRun) break;
    const scene::Scene trial = search_trial(c.sc, d.next_q);
    CollisionRun cr = run_collision(c, std::get<scene::Collision>(trial.problem));
    settle += cr.settle_wall;
    hydro += cr.hydro_wall;
    grav += cr.gravity_wall;
    ana += cr.analysis_wall;
    trials.push_back(trial_of(cr.r.fields, cr.r.ok));
    r.runs.push_back(trial_record(cr.r));
    r.steps += cr.r.steps;
    r.particles = std::max(r.particles, cr.r.particles);
    r.energy_relative_error = std::max(r.energy_relative_error, cr.r.energy_relative_error);
    if (!cr.r.ok) r.physics.push_back("run " + std::to_string(trials.size()) + " failed: " + cr.r.error);
    if (r.physics.size() < 8 && cr.r.ok)
      for (const auto& s : cr.r.physics) if (s.rfind("hydro phase", 0) == 0) r.physics.push_back("run " + std::to_string(trials.size()) + " " + s);
    if (c.obs.should_stop()) { r.ok = false; r.error = "cancelled"; return r; }
  }
  search_fields(plan, d, trials.size(), r);
  r.metrics["settle_seconds"] = settle;
  r.metrics["hydro_seconds"] = hydro;
  r.metrics["gravity_seconds"] = grav;
  r.metrics["analysis_seconds"] = ana;
  r.wall_seconds = since(t0);
  return r;
}

Result run_sphere(const Ctx& c, const scene::Sphere& sp) {
  Result r;
  const auto t0 = Clock::now();
  const auto b = target_body(c, sp.body);
  const eos::Material mat = material_of(sp.body.material);
  eos::MaterialTable mats;
  mats.add(mat);
  const double cs = sound_speed(mat.till), t_cross = 2 * sp.body.radius / cs;
  const double t_end = c.sc.t_end_given ? c.sc.t_end : sp.crossing_times * t_cross;
  Simulation<3> sim(b->particles, Domain<3>{}, std::move(mats), c.sc.solver, c.eta, extras_of(c));
  sim.initialise();
  sim.set_energy_scale(std::abs(sim.potential_energy()));
  r.particles = static_cast<std::int64_t>(b->particles.size());
  const double v_esc = std::sqrt(2 * c.grav.G * b->mass / sp.body.radius);
  auto radii = [&](double& rmax, double& rrms) {
    const auto& p = sim.particles();
    rmax = 0; rrms = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double rr = std::sqrt(p.x[0][i] * p.x[0][i] + p.x[1][i] * p.x[1][i] + p.x[2][i] * p.x[2][i]);
      rmax = std::max(rmax, rr);
      rrms += rr * rr;
    }
    rrms = std::sqrt(rrms / static_cast<double>(p.size()));
  };
  double rmax0, rrms0;
  radii(rmax0, rrms0);
  c.obs.on_snapshot(make_snapshot(sim));
  double vrms_max = 0;
  try {
    while (sim.time() < t_end * (1 - 1e-12)) {
      const double dt = sim.step(t_end - sim.time(), 1e-9 * t_end);
      const auto& p = sim.particles();
      double v2 = 0;
      for (std::size_t i = 0; i < p.size(); ++i) v2 += p.v[0][i] * p.v[0][i] + p.v[1][i] * p.v[1][i] + p.v[2][i] * p.v[2][i];
      vrms_max = std::max(vrms_max, std::sqrt(v2 / static_cast<double>(p.size())));
      c.obs.on_progress(Progress{sim.steps(), sim.time(), dt, t_end, sim.energy_relative_error(), since(t0)});
      if (c.obs.should_stop()) throw NumericalFailure("cancelled");
    }
    r.ok = true;
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  c.obs.on_snapshot(make_snapshot(sim));
  double rmax1, rrms1;
  radii(rmax1, rrms1);
  std::int64_t lifted = 0;
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double rr = std::sqrt(p.x[0][i] * p.x[0][i] + p.x[1][i] * p.x[1][i] + p.x[2][i] * p.x[2][i]);
    if (rr > rmax0 + 0.5 * b->spacing) ++lifted;
  }
  record_end(r, sim);
  r.fields["rms_speed_over_escape"] = vrms_max / v_esc;
  r.fields["radius_change"] = (rrms1 - rrms0) / rrms0;
  r.fields["outer_radius_change"] = (rmax1 - rmax0) / rmax0;
  r.fields["lifted_particles"] = static_cast<double>(lifted);
  r.fields["escape_speed"] = v_esc;
  r.fields["crossing_time"] = t_cross;
  r.metrics["central_pressure_model"] = b->central_pressure;
  r.metrics["settle_seconds"] = b->settle_wall;
  r.physics.push_back("self-gravity: on (tree, theta " + fmt(c.grav.theta) + ")");
  r.physics.push_back("body: " + std::to_string(p.size()) + " particles, settled for " + fmt(b->settle_time) +
                      " s with damping, then evolved undamped for " + fmt(r.t_end) + " s (" + fmt(r.t_end / t_cross) +
                      " crossing times 2R/c)");
  r.wall_seconds = since(t0);
  return r;
}

Result run_evrard(const Ctx& c, const scene::Evrard& ev) {
  Result r;
  const auto t0 = Clock::now();
  const auto pts = scene::evrard_cloud(ev.particles);
  const double m = 1.0 / static_cast<double>(pts.size());
  eos::Material gas;
  gas.name = "ideal_gas";
  gas.ideal.gamma = 5.0 / 3.0;
  eos::MaterialTable mats;
  mats.add(gas);
  Particles<3> p;
  for (const auto& x : pts) {
    const double rr = std::max(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), 1e-3);
    const double rho = 1 / (2 * std::numbers::pi * rr);
    p.push({x[0], x[1], x[2]}, {0, 0, 0}, m, rho, 0.05, c.eta * std::cbrt(m / rho), 0);
  }
  Extras ex = extras_of(c);
  ex.grav.G = 1;
  ex.gravity = true;
  ex.softening = 0.01;  // fixed, 1% of the cloud radius (adaptive softening would not conserve energy)
  const double t_end = c.sc.t_end_given ? c.sc.t_end : 3.0;
  Simulation<3> sim(std::move(p), Domain<3>{}, std::move(mats), c.sc.solver, c.eta, ex);
  sim.initialise();
  r.particles = static_cast<std::int64_t>(pts.size());
  c.obs.on_snapshot(make_snapshot(sim));
  double next = 0, emax = 0;
  // The 1D reference (analysis/evrard_reference.hpp, 1000 shells) at t = 0.8, the time at which
  // the literature compares profiles, and its energies.
  constexpr double kProfileTime = 0.8;
  const bool compare = t_end >= kProfileTime;
  const auto ref = analysis::evrard_reference(1000, compare ? std::vector<double>{kProfileTime} : std::vector<double>{},
                                              std::min(t_end, 3.0), 0.05);
  bool compared = false;
  auto compare_profiles = [&] {
    // Mass-weighted L1 over all particles of log10 rho, v_r and log10 u against the reference at
    // each particle's radius.
    const auto& pr = ref.profiles.front();
    const auto& q = sim.particles();
    double l_rho = 0, l_v = 0, l_u = 0, mass = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double rr = std::sqrt(q.x[0][i] * q.x[0][i] + q.x[1][i] * q.x[1][i] + q.x[2][i] * q.x[2][i]);
      const double vr = rr > 0 ? (q.x[0][i] * q.v[0][i] + q.x[1][i] * q.v[1][i] + q.x[2][i] * q.v[2][i]) / rr : 0;
      l_rho += q.m[i] * std::abs(std::log10(q.rho[i] / pr.at(pr.rho, rr)));
      l_v += q.m[i] * std::abs(vr - pr.at(pr.v, rr));
      l_u += q.m[i] * std::abs(std::log10(q.u[i] / pr.at(pr.u, rr)));
      mass += q.m[i];
    }
    r.fields["profile_time"] = kProfileTime;
    r.fields["profile_l1_log_rho"] = l_rho / mass;
    r.fields["profile_l1_v_r"] = l_v / mass;
    r.fields["profile_l1_log_u"] = l_u / mass;
    compared = true;
  };
  auto sample = [&] {
    r.history.push_back({{"t", sim.time()}, {"kinetic", sim.kinetic_energy()}, {"thermal", sim.internal_energy()},
                         {"potential", sim.potential_energy()}, {"total", sim.total_energy()}});
  };
  try {
    int out = 1;
    while (sim.time() < t_end * (1 - 1e-12)) {
      if (sim.time() >= next - 1e-12 * t_end) { sample(); next += 0.05; }
      const double t_out = t_end * out / c.sc.snapshots;
      double t_next = std::min(t_out, next);
      if (compare && !compared) t_next = std::min(t_next, kProfileTime);
      const double dt = sim.step(t_next - sim.time(), 1e-9 * t_end);
      emax = std::max(emax, sim.energy_relative_error());
      if (compare && !compared && sim.time() >= kProfileTime * (1 - 1e-12)) compare_profiles();
      if (sim.time() >= t_out * (1 - 1e-12)) { c.obs.on_snapshot(make_snapshot(sim)); ++out; }
      c.obs.on_progress(Progress{sim.steps(), sim.time(), dt, t_end, sim.energy_relative_error(), since(t0)});
      if (c.obs.should_stop()) throw NumericalFailure("cancelled");
    }
    sample();
    r.ok = true;
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  record_end(r, sim);
  r.fields["energy_relative_error_max"] = emax;
  r.fields["initial_total_energy"] = r.history.empty() ? 0 : r.history.front()["total"];
  // The reference's energy extremes, beside the run's (history: kinetic, thermal, potential).
  double k_ref = 0, th_ref = 0, w_ref = 0, k_run = 0, th_run = 0, w_run = 0;
  for (const auto& e : ref.energy) { k_ref = std::max(k_ref, e.kinetic); th_ref = std::max(th_ref, e.thermal); w_ref = std::min(w_ref, e.potential); }
  for (const auto& h : r.history) { k_run = std::max(k_run, h.at("kinetic")); th_run = std::max(th_run, h.at("thermal")); w_run = std::min(w_run, h.at("potential")); }
  r.metrics["reference_kinetic_max"] = k_ref;
  r.metrics["reference_thermal_max"] = th_ref;
  r.metrics["reference_potential_min"] = w_ref;
  r.metrics["kinetic_max"] = k_run;
  r.metrics["thermal_max"] = th_run;
  r.metrics["potential_min"] = w_run;
  r.physics.push_back("self-gravity: on (G = 1, tree, theta " + fmt(c.grav.theta) + ", kernel softening)");
  r.physics.push_back("Evrard cloud: " + std::to_string(pts.size()) +
                      " equal-mass particles, HCP lattice stretched to rho = 1/(2 pi r), u = 0.05, gamma = 5/3");
  r.physics.push_back(std::string("reference: 1D Lagrangian solution with 1000 shells (energy error ") +
                      fmt(ref.energy_relative_error, 2) + (compared ? "); profiles compared at t = 0.8" : ")"));
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace

Result run_body_scene(const scene::Scene& sc, Observer& obs, BodyCache& cache, const Checkpoint* resume) {
  Ctx c{sc, obs, cache, 1.0, true, {}};
  c.eta = sc.solver.eta > 0 ? sc.solver.eta : scene::default_eta(sc.solver.scheme, 3);
  c.gravity = sc.physics.self_gravity != scene::Physics::Gravity::kOff;
  c.grav.theta = sc.physics.theta;
  c.grav.alpha = sc.physics.alpha;
  Result r;
  try {
    if (resume && !std::holds_alternative<scene::Collision>(sc.problem))
      throw NumericalFailure("only collisions resume from a checkpoint (this scene restarts from t = 0)");
    if (const auto* col = std::get_if<scene::Collision>(&sc.problem)) r = run_collision(c, *col, resume).r;
    else if (const auto* q = std::get_if<scene::QdstarSearch>(&sc.problem)) r = run_search(c, *q);
    else if (const auto* sp = std::get_if<scene::Sphere>(&sc.problem)) r = run_sphere(c, *sp);
    else if (const auto* e = std::get_if<scene::Evrard>(&sc.problem)) r = run_evrard(c, *e);
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  return r;
}

}  // namespace qdstar::sim
