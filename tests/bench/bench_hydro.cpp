// qdstar hydro benchmark: runs one configuration and prints one JSON line with speed and error.
// tests/bench/run_benchmarks.py runs the matrix and writes docs/benchmarks.md.
//   qdstar_bench PROBLEM N [key=value ...]
//   PROBLEM: sod1d | sod3d (SWIFT's periodic setup) | toro3 (Toro's test 3, pressure ratio 1e5) | noh2d |
//            noh3d | sedov3d | gresho2d | basalt1d
//   keys: scheme=gsph|sph order=1|2 interp=point|linear|cubic kernel=gaussian|wendland_c2
//         riemann=exact|vanleer|acoustic tillotson=arith|geom|acoustic threads=N t_end=T eta=H_FACTOR cfl=C
//         SPH: av_alpha=A av_beta=B av_alpha_min=A_MIN av_decay=SIGMA cond=ALPHA_U symwork=0|1 (scene.hpp Solver;
//         old Monaghan scheme: av_alpha_min=1 cond=0)  profile=1: the last snapshot's x, rho, v_x, P
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "core/error.hpp"
#include "results/results_json.hpp"
#include "sim/run.hpp"

using namespace qdstar;

namespace {

struct Capture : sim::Observer {
  sim::Snapshot last;
  bool keep = false;
  void on_snapshot(const sim::Snapshot& s) override { if (keep) last = s; }
};

double peak_rss_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) * 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s PROBLEM N [key=value ...]\n", argv[0]);
    return 2;
  }
  const std::string problem = argv[1];
  const int n = std::atoi(argv[2]);
  std::map<std::string, std::string> kv;
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq != std::string::npos) kv[a.substr(0, eq)] = a.substr(eq + 1);
  }
  auto get = [&](const std::string& k, const std::string& d) { return kv.count(k) ? kv[k] : d; };
  scene::Scene s;
  s.name = problem;
  scene::Solver& v = s.solver;
  v.scheme = get("scheme", "gsph") == "sph" ? scene::Scheme::kSPH : scene::Scheme::kGSPH;
  v.order = std::atoi(get("order", "2").c_str());
  const std::string interp = get("interp", "linear");
  const std::string kern = get("kernel", "default");
  v.kernel = kern == "gaussian" ? scene::Kernel::kGaussian
             : kern == "wendland_c2" ? scene::Kernel::kWendlandC2
                                     : scene::Kernel::kDefault;
  v.interpolation = interp == "point" ? scene::Interpolation::kPoint
                    : interp == "cubic" ? scene::Interpolation::kCubic
                                        : scene::Interpolation::kLinear;
  const std::string rs = get("riemann", "exact");
  v.riemann = rs == "vanleer" ? scene::RiemannSolver::kVanLeer
              : rs == "acoustic" ? scene::RiemannSolver::kAcoustic
                                 : scene::RiemannSolver::kExact;
  const std::string tl = get("tillotson", "arith");
  v.tillotson = tl == "geom" ? scene::TillotsonRiemann::kEffectiveGammaGeometric
                : tl == "acoustic" ? scene::TillotsonRiemann::kAcoustic
                                   : scene::TillotsonRiemann::kEffectiveGammaArithmetic;
  v.threads = std::atoi(get("threads", "0").c_str());
  v.eta = std::atof(get("eta", "0").c_str());
  auto num = [&](const char* k, double& f) { if (kv.count(k)) f = std::atof(kv[k].c_str()); };
  num("av_alpha", v.av_alpha);
  num("av_beta", v.av_beta);
  num("av_alpha_min", v.av_alpha_min);
  num("av_decay", v.av_decay);
  num("cond", v.conductivity_alpha);
  num("cfl", v.cfl);
  if (kv.count("symwork")) v.sph_symmetric_work = kv["symwork"] == "1";
  if (problem == "sod1d" || problem == "sod3d") {
    scene::ShockTube t;
    t.left = {1.0, 0.0, 1.0, {}};
    t.right = {0.125, 0.0, 0.1, {}};
    t.particles = n;
    if (problem == "sod1d") {
      s.dimension = 1;
      s.t_end = 0.2;
      if (kv.count("rest")) t.right = t.left;  // diagnostics: a tube at rest (uniform state)
    } else {  // SWIFT's 3D Sod: x in [0, 2], periodic, gamma 5/3, L1 over 0.5 < x < 1.5
      s.dimension = 3;
      s.t_end = 0.2;
      t.gamma = 5.0 / 3.0;
      t.length = 2.0;
      t.interface = 1.0;
      t.periodic = true;
    }
    s.problem = t;
  } else if (problem == "toro3") {  // Toro (2009) test 3: the left half of the blast wave problem
    s.dimension = 1;
    s.t_end = 0.012;
    scene::ShockTube t;
    t.left = {1.0, 0.0, 1000.0, {}};
    t.right = {1.0, 0.0, 0.01, {}};
    t.particles = n;
    s.problem = t;
  } else if (problem == "noh2d" || problem == "noh3d") {
    s.dimension = problem == "noh2d" ? 2 : 3;
    s.t_end = 0.6;
    s.problem = scene::Noh{n, 5.0 / 3.0};
  } else if (problem == "sedov3d") {
    s.dimension = 3;
    s.t_end = 0.05;
    s.problem = scene::Sedov{n, 5.0 / 3.0, 1.0};
  } else if (problem == "gresho2d") {
    s.dimension = 2;
    s.t_end = 0.5;
    s.problem = scene::Gresho{n};
  } else if (problem == "basalt1d") {
    s.dimension = 1;
    s.t_end = 5e-5;
    scene::ShockTube t;
    t.material = "basalt";
    t.left = {2700, 2000, {}, 0.0};
    t.right = {2700, 0, {}, 0.0};
    t.particles = n;
    s.problem = t;
  } else {
    std::fprintf(stderr, "unknown problem %s\n", problem.c_str());
    return 2;
  }
  if (kv.count("t_end")) s.t_end = std::atof(kv["t_end"].c_str());
  Capture obs;
  obs.keep = problem == "basalt1d" || kv.count("profile");
  sim::Result r;
  try {
    r = sim::run(s, obs);
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const double ps = static_cast<double>(r.steps) * static_cast<double>(r.particles);
  const qdstar::sim::L1Error l1 = r.l1.value_or(qdstar::sim::L1Error{});
  std::printf("{\"code\":\"qdstar\",\"problem\":\"%s\",\"n\":%d,\"scheme\":\"%s\",\"order\":%d,\"interp\":\"%s\","
              "\"riemann\":\"%s\",\"tillotson\":\"%s\",\"threads\":%d,\"ok\":%s,\"error\":\"%s\",\"particles\":%lld,"
              "\"steps\":%lld,\"t_end\":%g,\"wall_seconds\":%.4f,\"ns_per_particle_step\":%.1f,"
              "\"l1_density\":%.6g,\"l1_velocity\":%.6g,\"l1_pressure\":%.6g,\"energy_error\":%.3g,"
              "\"peak_rss_bytes\":%.0f",
              problem.c_str(), n, get("scheme", "gsph").c_str(), v.order, interp.c_str(), rs.c_str(), tl.c_str(),
              v.threads, r.ok ? "true" : "false", r.error.c_str(), static_cast<long long>(r.particles),
              static_cast<long long>(r.steps), r.t_end, r.wall_seconds, ps > 0 ? 1e9 * r.wall_seconds / ps : 0.0,
              l1.density, l1.velocity, l1.pressure, r.energy_relative_error, peak_rss_bytes());
  const nlohmann::json summary = r;  // the metrics as summary.json has them
  for (const auto& line : r.provenance)
    if (line.rfind("time per phase", 0) == 0) std::printf(",\"phase_times\":\"%s\"", line.c_str());
  for (const auto& [k, val] : summary["metrics"].items())
    std::printf(",\"%s\":%.6g", k.c_str(), val.is_number() ? val.get<double>() : std::nan(""));
  if (problem == "basalt1d" && obs.last.particles() > 0) {
    // The shocked plateau (0.40 < x < 0.70 holds both shocked slabs at t = 5e-5): mean density, P.
    const auto& xs = obs.last.values<double>("Coordinates");
    const auto& rhos = obs.last.values<double>("Density");
    const auto& pres = obs.last.values<double>("Pressure");
    double rho = 0, p = 0;
    int cnt = 0;
    for (std::size_t i = 0; i < obs.last.particles(); ++i) {
      const double x = xs[3 * i];
      if ((x > 0.40 && x < 0.52) || (x > 0.58 && x < 0.70)) { rho += rhos[i]; p += pres[i]; ++cnt; }
    }
    std::printf(",\"plateau_density\":%.8g,\"plateau_pressure\":%.8g", rho / std::max(cnt, 1), p / std::max(cnt, 1));
    std::printf(",\"profile_density\":[");
    for (std::size_t i = 0; i < obs.last.particles(); ++i) std::printf("%s%.8g", i ? "," : "", rhos[i]);
    std::printf("]");
  }
  if (kv.count("profile") && obs.last.particles() > 0) {
    const auto& xs = obs.last.values<double>("Coordinates");
    const auto& vs = obs.last.values<double>("Velocities");
    const char* names[] = {"x", "density", "velocity", "pressure"};
    for (int f = 0; f < 4; ++f) {
      std::printf(",\"profile_%s\":[", names[f]);
      const auto& d = f == 2 ? vs : f == 0 ? xs : obs.last.values<double>(f == 1 ? "Density" : "Pressure");
      const std::size_t stride = f == 0 || f == 2 ? 3 : 1;  // vectors are padded to 3
      for (std::size_t i = 0; i < obs.last.particles(); ++i) std::printf("%s%.8g", i ? "," : "", d[stride * i]);
      std::printf("]");
    }
  }
  std::printf("}\n");
  return r.ok ? 0 : 3;
}
