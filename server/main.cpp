// qdstard: the gRPC service, and scenes from the command line.
//   qdstard serve --data DIR --listen ADDR --workers N [--config FILE]   the service (docs/architecture.md)
//   qdstard run SCENE.json --out-dir DIR [--threads N]   one scene; snapshots + summary.json in DIR
//   qdstard demo [--out-dir DIR] [--threads N]           Sod tube and a small 3D Sedov blast vs exact
//   qdstard user add NAME [--admin] | list | revoke NAME --data DIR   users and their tokens (auth.hpp)
// (--out/-o, the old spelling of --out-dir/-d, still works with a warning.) --config FILE: an INI
// file read by CLI11 with the serve options in a [serve] section (deploy/qdstard.conf).
// Data on stdout, progress and errors on stderr. Exit codes (common/cli/exit_codes.hpp, the same
// table as qdstar's, docs/api.md): 0 ok, 1 I/O or internal error, 2 usage error or invalid scene,
// 4 the run failed (numerically), 130 interrupted.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "convert.hpp"
#include "core/error.hpp"
#include "demo.hpp"
#include "results/results_json.hpp"
#include "auth.hpp"
#include "runner.hpp"
#include "service.hpp"
#include "work.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace {

using namespace qdstar;
using namespace qdstar::server;

/// Read a scene file ("-" = standard input). Returns false with a message on failure.
bool read_text(const std::string& path, std::string& text, std::string& error) {
  std::ifstream file;
  if (path != "-") {
    file.open(path, std::ios::binary);
    if (!file) {
      error = "cannot read " + path;
      return false;
    }
  }
  std::istream& in = path == "-" ? std::cin : file;
  std::ostringstream ss;
  ss << in.rdbuf();
  text = ss.str();
  if (in.bad()) {
    error = "cannot read " + path;
    return false;
  }
  return true;
}

struct Prepared {
  scene::Scene scene;
  std::string canonical;
};

/// JSON -> validated engine scene (with the command line's thread count). Prints the error naming the
/// field and returns nullopt for an invalid scene.
std::optional<Prepared> prepare(const std::string& source, const std::string& text, std::optional<int> threads) {
  try {
    const v1::Scene msg = parse_scene_json(text);
    Prepared p{to_engine(msg), canonical_json(msg)};
    if (threads) p.scene.solver.threads = *threads;
    scene::validate(p.scene);
    return p;
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "qdstard: invalid scene %s: %s\n", source == "-" ? "<stdin>" : source.c_str(), e.what());
    return std::nullopt;
  }
}

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void print_result(const RunOutcome& o) {
  const auto& r = o.result;
  std::printf("ok                     %s\n", r.ok ? "true" : "false");
  if (!r.error.empty()) std::printf("error                  %s\n", r.error.c_str());
  std::printf("steps                  %lld\n", static_cast<long long>(r.steps));
  std::printf("particles              %lld\n", static_cast<long long>(r.particles));
  std::printf("t_end                  %s\n", fmt("%.6g", r.t_end).c_str());
  std::printf("wall_seconds           %s\n", fmt("%.3f", r.wall_seconds).c_str());
  std::printf("energy_relative_error  %s\n", fmt("%.3e", r.energy_relative_error).c_str());
  if (r.l1) {
    std::printf("l1 density             %s\n", fmt("%.4e", r.l1->density).c_str());
    std::printf("l1 velocity            %s\n", fmt("%.4e", r.l1->velocity).c_str());
    std::printf("l1 pressure            %s\n", fmt("%.4e", r.l1->pressure).c_str());
  }
  const nlohmann::json summary = r;  // the metrics as summary.json has them
  for (const auto& [k, v] : summary["metrics"].items())
    std::printf("%-22s %s\n", k.c_str(), fmt("%.6g", v.is_number() ? v.get<double>() : std::nan("")).c_str());
  if (!o.final_snapshot.empty()) std::printf("final_snapshot         %s\n", o.final_snapshot.c_str());
  if (!o.summary.empty()) std::printf("summary                %s\n", o.summary.c_str());
}

int cmd_run(const std::string& scene_path, const std::string& out_dir, std::optional<int> threads) {
  std::string text, error;
  if (!read_text(scene_path, text, error)) {
    std::fprintf(stderr, "qdstard: %s\n", error.c_str());
    return kExitUsage;
  }
  const auto prepared = prepare(scene_path, text, threads);
  if (!prepared) return kExitUsage;
  const std::string label = prepared->scene.name.empty() ? std::filesystem::path(scene_path).stem().string()
                                                         : prepared->scene.name;
  const RunOutcome o = run_scene(prepared->scene, {out_dir, label, prepared->canonical});
  print_result(o);
  return o.exit_code;
}

/// A hydro scene's measured (or, `exact`, its exact) shock radius, or null.
const double* shock_radius(const sim::Result& r, bool exact) {
  const auto* h = r.get<results::HydroResult>();
  if (h == nullptr) return nullptr;
  const auto& v = exact ? h->shock_radius_exact : h->shock_radius;
  return v ? &*v : nullptr;
}

int cmd_demo(const std::string& out_dir, std::optional<int> threads) {
  std::vector<std::pair<std::string, RunOutcome>> outcomes;
  int exit_code = kExitOk;
  for (const auto& c : kDemoCases) {
    const std::string name(c.name);
    const auto prepared = prepare("demo:" + name, std::string(c.json), threads);
    if (!prepared) return kExitIo;  // a built-in scene must be valid
    std::fprintf(stderr, "qdstard demo: %s -> %s\n", name.c_str(), (std::filesystem::path(out_dir) / name).c_str());
    RunOutcome o = run_scene(prepared->scene, {std::filesystem::path(out_dir) / name, name, prepared->canonical});
    if (o.exit_code != kExitOk && exit_code == kExitOk) exit_code = o.exit_code;
    outcomes.emplace_back(name, std::move(o));
    if (exit_code == kExitInterrupted) break;
  }

  std::printf("\n%-10s %9s %7s %9s %11s %11s %11s %12s  %s\n", "problem", "particles", "steps", "wall [s]",
              "L1 density", "L1 velocity", "L1 pressure", "energy error", "status");
  for (const auto& [name, o] : outcomes) {
    const auto& r = o.result;
    const auto l1 = [&](double v) { return r.l1 ? fmt("%.3e", v) : std::string("n/a"); };
    const sim::L1Error e = r.l1.value_or(sim::L1Error{});
    std::printf("%-10s %9lld %7lld %9s %11s %11s %11s %12s  %s\n", name.c_str(), static_cast<long long>(r.particles),
                static_cast<long long>(r.steps), fmt("%.2f", r.wall_seconds).c_str(), l1(e.density).c_str(),
                l1(e.velocity).c_str(), l1(e.pressure).c_str(), fmt("%.2e", r.energy_relative_error).c_str(),
                r.ok ? "ok" : ("FAILED: " + r.error).c_str());
  }
  for (const auto& [name, o] : outcomes) {
    const double* radius = shock_radius(o.result, false);
    const double* exact = shock_radius(o.result, true);
    if (radius == nullptr) {
      if (name.rfind("sedov", 0) == 0 && o.result.ok) {
        std::printf("%s shock radius: n/a (the engine reported no \"shock_radius\" metric)\n", name.c_str());
      }
      continue;
    }
    std::printf("%s shock radius: %s", name.c_str(), fmt("%.4f", *radius).c_str());
    if (exact != nullptr && *exact != 0) {
      std::printf(" (exact %s, error %s%%)", fmt("%.4f", *exact).c_str(),
                  fmt("%+.2f", 100.0 * (*radius - *exact) / *exact).c_str());
    }
    std::printf("\n");
  }
  std::printf("outputs under %s\n", out_dir.c_str());
  return exit_code;
}

}  // namespace

/// The deprecated spelling -o/--out of --out-dir/-d: a hidden option that still works, with a warning.
struct Deprecated {
  std::string value;
  CLI::Option* option = nullptr;
};
void add_deprecated_out(CLI::App& cmd, Deprecated& d) {
  d.option = cmd.add_option("-o,--out", d.value, "Deprecated: --out-dir")->group("");
}
/// `into` = the alias's value if it was given (with a warning on stderr).
void apply_deprecated_out(const Deprecated& d, const std::string& command, std::string& into) {
  if (d.option == nullptr || d.option->count() == 0) return;
  std::fprintf(stderr, "qdstard %s: --out/-o is deprecated (-o is the output format in qdstar): use --out-dir/-d\n",
               command.c_str());
  into = d.value;
}

int main(int argc, char** argv) {
  // The name is given so that usage lines print "qdstard", not the binary's full path.
  CLI::App app{"qdstard " QDSTAR_VERSION ": Godunov SPH collision simulations (gRPC service and runner)", "qdstard"};
  app.set_version_flag("--version", QDSTAR_VERSION);
  app.require_subcommand(1);
  app.fallthrough();  // --config also after the subcommand (qdstard serve --config FILE)
  // The config file: INI with the options of `serve` (their long names) in a [serve] section;
  // an option given on the command line wins; each value goes through the option's own checks.
  app.set_config("--config", "", "INI file with the serve options in a [serve] section (e.g. workers = 2; "
                                 "see deploy/qdstard.conf); the command line overrides it");
  app.allow_config_extras(CLI::config_extras_mode::error);

  std::string scene_path, run_out, demo_out = "out/demo";
  Deprecated run_out_old, demo_out_old;
  std::optional<int> threads;

  auto* run = app.add_subcommand("run", "Run one scene; write DIR/snapshot_NNNN.hdf5, snapshots.xdmf, summary.json");
  run->add_option("scene", scene_path, "Scene file (proto3 JSON of qdstar.v1.Scene; - reads stdin)")->required();
  auto* run_out_opt = run->add_option("-d,--out-dir", run_out, "Output directory (created if missing; required)");
  add_deprecated_out(*run, run_out_old);
  run_out_opt->excludes(run_out_old.option);
  run->add_option("-t,--threads", threads, "OpenMP threads, overriding solver.threads (0 = all)")
      ->check(CLI::NonNegativeNumber);

  auto* demo = app.add_subcommand("demo", "Sod shock tube and a small 3D Sedov blast, errors against exact solutions");
  auto* demo_out_opt = demo->add_option("-d,--out-dir", demo_out, "Output directory")->capture_default_str();
  add_deprecated_out(*demo, demo_out_old);
  demo_out_opt->excludes(demo_out_old.option);
  demo->add_option("-t,--threads", threads, "OpenMP threads (0 = all)")->check(CLI::NonNegativeNumber);

  ServeConfig cfg;
  std::string data_dir = cfg.data.string();
  auto* serve_cmd = app.add_subcommand("serve", "Serve the gRPC API: queue, run and store jobs and sweeps under DATA");
  serve_cmd->add_option("--data", data_dir, "Data directory: DATA/qdstar.sqlite, DATA/jobs/, DATA/bodies/")->capture_default_str();
  serve_cmd->add_option("--listen", cfg.listen, "Address to listen on (host:port, unix:PATH)")->capture_default_str();
  serve_cmd->add_option("--workers", cfg.workers, "Jobs run at once")->check(CLI::Range(1, 256))->capture_default_str();
  serve_cmd->add_option("--threads-per-job", cfg.threads_per_job, "OpenMP threads per job (0 = cores / workers)")
      ->check(CLI::Range(0, 1024))->capture_default_str();
  serve_cmd->add_option("--max-particles", cfg.max_particles, "Largest job, particles")->check(CLI::Range(1LL, 2'000'000'000LL))->capture_default_str();
  serve_cmd->add_option("--max-queued", cfg.max_queued, "Most queued jobs")->check(CLI::Range(1LL, 10'000'000LL))->capture_default_str();
  serve_cmd->add_option("--max-jobs-per-user", cfg.max_jobs_per_user, "Most unfinished jobs of one user (a search counts once)")
      ->check(CLI::Range(1LL, 10'000'000LL))->capture_default_str();
  serve_cmd->add_option("--max-running-per-user", cfg.max_running_per_user, "Most jobs of one user running at once (0: no limit)")
      ->check(CLI::Range(0, 256))->capture_default_str();
  serve_cmd->add_option("--max-calls-per-second", cfg.max_calls_per_second, "Calls per second of one user, bursts of twice that (0: no limit)")
      ->check(CLI::Range(0.0, 1e6))->capture_default_str();
  serve_cmd->add_option("--executor", cfg.executor, "Where jobs run: local (worker threads) or slurm (a batch job each, "
                                                 "running qdstard work on a node that shares the data directory)")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  serve_cmd->add_option("--slurm-partition", cfg.slurm.partition, "sbatch --partition (default: Slurm's)");
  serve_cmd->add_option("--slurm-account", cfg.slurm.account, "sbatch --account");
  serve_cmd->add_option("--slurm-qos", cfg.slurm.qos, "sbatch --qos");
  serve_cmd->add_option("--slurm-options", cfg.slurm.options, "More sbatch arguments, separated by spaces");
  serve_cmd->add_option("--slurm-minutes", cfg.slurm.minutes, "Time limit of a batch job: this many minutes...")
      ->check(CLI::Range(1.0, 1e6))->capture_default_str();
  serve_cmd->add_option("--slurm-minutes-per-million", cfg.slurm.minutes_per_million, "...plus this many per million particles")
      ->check(CLI::Range(0.0, 1e7))->capture_default_str();
  serve_cmd->add_option("--slurm-cpus", cfg.slurm.cpus, "CPUs (OpenMP threads) of a batch job (0: --threads-per-job, else 1)")
      ->check(CLI::Range(0, 4096))->capture_default_str();
  serve_cmd->add_option("--slurm-data", cfg.slurm.data, "The data directory as the compute nodes see it (default: --data, absolute)");
  serve_cmd->add_option("--slurm-qdstard", cfg.slurm.qdstard, "qdstard as the compute nodes see it (default: this binary)");
  serve_cmd->add_option("--slurm-max-submissions", cfg.slurm.max_submissions,
                        "Batch jobs per job (each ended early: timeout, node failure, preemption) before it fails")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  serve_cmd->add_option("--slurm-max-jobs", cfg.slurm.max_jobs, "Batch jobs in flight at most")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  serve_cmd->add_option("--max-failed-auth-per-second", cfg.max_failed_auth_per_second,
                        "Calls with a missing or bad token per second from one client address, bursts of 10 (0: no limit)")
      ->check(CLI::Range(0.0, 1e6))->capture_default_str();
  serve_cmd->add_option("--max-watches-per-user", cfg.max_watches_per_user, "Most open watch streams of one user")
      ->check(CLI::Range(1, 1'000'000))->capture_default_str();
  serve_cmd->add_option("--max-watches", cfg.max_watches, "Most open watch streams in all")
      ->check(CLI::Range(1, 1'000'000))->capture_default_str();
  serve_cmd->add_option("--min-free-mb", cfg.min_free_mb, "Free space on the data directory's disk below which new jobs are refused, MiB")
      ->check(CLI::Range(0.0, 1e9))->capture_default_str();
  serve_cmd->add_option("--checkpoint-seconds", cfg.checkpoint_seconds, "Wall time between checkpoints of a running job, s")
      ->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  serve_cmd->add_option("--drain-seconds", cfg.drain_seconds, "SIGTERM: longest wait for running jobs to checkpoint, s")
      ->check(CLI::Range(0.0, 3600.0))->capture_default_str();
  serve_cmd->add_option("--tls-cert", cfg.tls_cert, "Certificate chain of the server (PEM): TLS on the port, with --tls-key")
      ->check(CLI::ExistingFile);
  serve_cmd->add_option("--tls-key", cfg.tls_key, "Private key of --tls-cert (PEM)")->check(CLI::ExistingFile);
  serve_cmd->add_option("--tls-client-ca", cfg.tls_client_ca, "CA (PEM): clients must present a certificate it signed (mTLS)")
      ->check(CLI::ExistingFile);
  serve_cmd->add_flag("--insecure", cfg.insecure,
                      "Allow plaintext, or a store without users, on an address other than loopback (refused otherwise)");
  serve_cmd->add_option("--metrics-listen", cfg.metrics_listen, "HOST:PORT of a Prometheus endpoint, http://HOST:PORT/metrics (default: none)");
  serve_cmd->add_option("--reflection", cfg.reflection, "gRPC reflection: on, off, or auto (on unless the store has users)")
      ->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();

  std::string user_data = cfg.data.string(), user_name;
  bool user_admin = false;
  std::string work_data, work_job;
  auto* work_cmd = app.add_subcommand("work", "Run one job handed out by a server (DATA/jobs/ID/work.json) away from its store, "
                                              "reporting to files; for cluster executors");
  work_cmd->add_option("--data", work_data, "The data directory as this machine sees it")->required();
  work_cmd->add_option("--job", work_job, "The job id")->required();
  auto* user_cmd = app.add_subcommand("user", "Users of `serve` and their bearer tokens (the store keeps only a hash)");
  user_cmd->require_subcommand(1);
  auto* user_add_cmd = user_cmd->add_subcommand("add", "Add NAME (or give a revoked NAME a new token); print its token once on stdout");
  user_add_cmd->add_option("name", user_name, "User name: 1-64 of A-Z a-z 0-9 . _ -")->required();
  user_add_cmd->add_flag("--admin", user_admin, "An admin sees and cancels every user's jobs");
  auto* user_list_cmd = user_cmd->add_subcommand("list", "List the users: name, role, when the token was issued, state");
  auto* user_revoke_cmd = user_cmd->add_subcommand("revoke", "Revoke NAME's token at once (their jobs stay)");
  user_revoke_cmd->add_option("name", user_name, "User name")->required();
  for (auto* c : {user_add_cmd, user_list_cmd, user_revoke_cmd})
    c->add_option("--data", user_data, "Data directory of the server (DATA/qdstar.sqlite)")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ConfigError& e) {
    // CLI11 names the key; say where the keys go.
    std::fprintf(stderr, "qdstard: --config: %s (the serve options go in a [serve] section, by their long names)\n",
                 e.what());
    return kExitUsage;
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help, version or the error
    return rc == 0 ? kExitOk : kExitUsage;
  }
  apply_deprecated_out(run_out_old, "run", run_out);
  apply_deprecated_out(demo_out_old, "demo", demo_out);
  if (*run && run_out.empty()) {
    std::fprintf(stderr, "qdstard run: --out-dir DIR is required\nRun with --help for more information.\n");
    return kExitUsage;
  }

  if (*serve_cmd) {
    cfg.data = data_dir;
    return serve(cfg);
  }
  if (*work_cmd) return cmd_work(work_data, work_job);
  if (*user_add_cmd) return user_add(user_data, user_name, user_admin);
  if (*user_list_cmd) return user_list(user_data);
  if (*user_revoke_cmd) return user_revoke(user_data, user_name);
  install_stop_handlers();
  try {
    if (*run) return cmd_run(scene_path, run_out, threads);
    return cmd_demo(demo_out, threads);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: internal error: %s\n", e.what());
    return kExitIo;
  }
}
