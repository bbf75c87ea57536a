// qdstar: command-line client of the qdstard service (proto/qdstar/v1/service.proto).
//
//   qdstar submit SCENE.json [--key K] [--priority P] [--label k=v ...] [--watch]
//   qdstar sweep (--radii R,.. --materials M,.. --speeds V,.. --angles A,.. --particles N,..
//                 [--impactor-material M] [--max-runs N] | --file SWEEP.json)
//                [--name N] [--key K] [--priority P] [--label k=v ...] [--watch]
//   qdstar watch ID            progress of a job or sweep until it finishes
//   qdstar list [--state S ...] [--kind K] [--sweep ID] [--parent ID] [--label k=v ...] [--limit N] [--all]
//                (no --limit: one page; --limit N: at most N; --limit 0 or --all: every page)
//   qdstar list --sweeps [--state S ...] [--limit N] [--all]
//   qdstar get ID | cancel ID
//   qdstar curve --material M --speed V --angle A [--particles N] [--tolerance T] [--plot FILE.svg]
//   qdstar export JOB_ID [--name SNAPSHOT] [--out FILE]
//   qdstar render SNAPSHOT.hdf5 --out IMAGE.png|IMAGE.ppm [--axis x|y|z] [--width PX] [--slab W] ...
//   qdstar version
// Global options (before or after the subcommand): --server ADDR (else $QDSTAR_SERVER, else
// localhost:50051), TLS with --tls (system roots), --tls-ca FILE ($QDSTAR_TLS_CA), --tls-cert and
// --tls-key (client certificate; $QDSTAR_TLS_CERT, $QDSTAR_TLS_KEY), --token TOKEN ($QDSTAR_TOKEN; a
// server with users asks for one), --timeout SECONDS (per call,
// default 30; none for watch and export streams),
// -o table|json (JSON: one object per line, JSON Lines for streams and lists; watch streams emit
// {"event": "job"|"sweep", ...} lines, off a terminal with -o table short plain lines on stderr).
// Radii (sweep --radii) are in m, or with a unit suffix (10km); the curve's plot shows km.
// Data on stdout; progress, messages and errors on stderr.
// Exit codes: 0 ok, 1 local I/O or internal error, 2 usage error (bad arguments, unreadable or invalid
// input file), 3 server error (unreachable, or a gRPC error such as INVALID_ARGUMENT or NOT_FOUND,
// printed as "qdstar: CODE: message"), 4 the watched job or sweep failed or was cancelled.
#include <google/protobuf/stubs/common.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>

#include "commands.hpp"
#include "output.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace {

using namespace qdstar::client;

constexpr const char* kFooter =
    "Global options --server ADDR (else $QDSTAR_SERVER, else localhost:50051; plaintext unless\n"
    "--tls, --tls-ca FILE ($QDSTAR_TLS_CA) or --tls-cert/--tls-key), --token TOKEN\n"
    "($QDSTAR_TOKEN), --timeout SECONDS and\n"
    "-o table|json go before or after the subcommand.\n"
    "Exit codes: 0 ok, 1 local I/O error, 2 usage error (bad arguments, unreadable or invalid\n"
    "input file), 3 server error (unreachable, INVALID_ARGUMENT, NOT_FOUND, ...), 4 the job or\n"
    "sweep failed or was cancelled (watch, submit/sweep --watch).";

int print_version(Format f) {
  const std::string protobuf = google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION);
  if (f == Format::kJson) {
    std::printf(
        "%s\n",
        json_line(Json{{"version", QDSTAR_VERSION}, {"grpc", grpc::Version()}, {"protobuf", protobuf}}).c_str());
  } else {
    std::printf("qdstar %s (gRPC %s, protobuf %s)\n", QDSTAR_VERSION, grpc::Version().c_str(), protobuf.c_str());
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // The name is given so that usage lines print "qdstar", not the binary's full path.
  CLI::App app{"qdstar " QDSTAR_VERSION ": client of the qdstard Godunov SPH collision service", "qdstar"};
  app.footer(kFooter);
  app.set_version_flag("--version", QDSTAR_VERSION);
  app.require_subcommand(1);
  app.fallthrough();  // global options also after the subcommand (inherited by the subcommands)

  std::string server;
  double timeout = 30;
  std::string format = "table";
  app.add_option("--server", server, "Server address HOST:PORT (default: $QDSTAR_SERVER or localhost:50051)");
  app.add_option("--timeout", timeout, "Deadline of each call, s (0: none; watch and export have none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  TlsArgs tls;
  app.add_flag("--tls", tls.tls, "TLS to the server, verified against the system's roots (or --tls-ca)");
  app.add_option("--tls-ca", tls.ca, "CA certificate (PEM) that signed the server's (default: $QDSTAR_TLS_CA); implies --tls");
  app.add_option("--tls-cert", tls.cert, "Client certificate (PEM) for a server that requires one (default: $QDSTAR_TLS_CERT)");
  app.add_option("--tls-key", tls.key, "Private key of --tls-cert (PEM) (default: $QDSTAR_TLS_KEY)");
  std::string token;
  app.add_option("--token", token, "Bearer token of your user on the server (default: $QDSTAR_TOKEN)");
  app.add_option("-o,--output", format, "Output format: table or json (one JSON object per line)")
      ->check(CLI::IsMember({"table", "json"}))
      ->capture_default_str();

  SubmitArgs submit;
  auto* c_submit = app.add_subcommand("submit", "Submit a scene (proto3 JSON of qdstar.v1.Scene; - reads stdin)");
  c_submit->add_option("scene", submit.scene_path, "Scene file")->required();
  c_submit->add_option("--key", submit.key, "Idempotency key (<= 128 characters)");
  c_submit->add_option("--priority", submit.priority, "Priority, higher runs first")->check(CLI::Range(-1000, 1000));
  c_submit->add_option("--label", submit.labels, "Label KEY=VALUE (repeatable)")->allow_extra_args(false);
  c_submit->add_flag("--watch", submit.watch, "Watch the job until it finishes");

  SweepArgs sweep;
  auto* c_sweep = app.add_subcommand("sweep", "Submit a sweep of Q_D* searches (a grid, or a SubmitSweepRequest file)");
  c_sweep->add_option("--name", sweep.name, "Sweep name");
  auto* o_file = c_sweep->add_option("--file", sweep.file, "SubmitSweepRequest in JSON (- reads stdin)");
  const auto grid_option = [&](auto* opt) { opt->delimiter(',')->excludes(o_file); };
  grid_option(c_sweep->add_option("--radii,--grid-radii", sweep.radii,
                                  "Target radii, m, or with a unit: 10km (comma-separated; --grid-radii: the old name)"));
  grid_option(c_sweep->add_option("--materials", sweep.materials, "Target materials (basalt, granite, iron, ice)"));
  grid_option(c_sweep->add_option("--speeds", sweep.speeds, "Impact speeds, m/s"));
  grid_option(c_sweep->add_option("--angles", sweep.angles, "Impact angles from head-on, degrees"));
  grid_option(c_sweep->add_option("--particles", sweep.particles, "Target particle counts"));
  c_sweep->add_option("--impactor-material", sweep.impactor_material, "Impactor material (default: the target's)")
      ->excludes(o_file);
  c_sweep->add_option("--max-runs", sweep.max_runs, "Runs per search")->check(CLI::Range(4, 40))->excludes(o_file);
  c_sweep->add_option("--key", sweep.key, "Idempotency key");
  c_sweep->add_option("--priority", sweep.priority, "Priority of its jobs")->check(CLI::Range(-1000, 1000));
  c_sweep->add_option("--label", sweep.labels, "Label KEY=VALUE (repeatable)")->allow_extra_args(false);
  c_sweep->add_flag("--watch", sweep.watch, "Watch the sweep until it finishes");

  std::string id;
  auto* c_watch = app.add_subcommand("watch", "Show the progress of a job or sweep until it finishes");
  c_watch->add_option("id", id, "job-... or sweep-...")->required();

  ListArgs list;
  auto* c_list = app.add_subcommand("list", "List jobs (or sweeps)");
  c_list->add_option("--state", list.states, "Only these states (QUEUED, RUNNING, ...; repeatable)")->delimiter(',');
  c_list->add_option("--kind", list.kind, "Only this kind (collision, qdstar, shock_tube, ...)");
  c_list->add_option("--sweep", list.sweep_id, "Only the jobs of this sweep");
  c_list->add_option("--parent", list.parent_id, "Only the trials of this search job");
  c_list->add_option("--label", list.labels, "Only jobs with label KEY=VALUE (repeatable)")->allow_extra_args(false);
  c_list->add_option("--limit", list.limit, "At most N, over as many pages as it takes (0: no limit, as --all; "
                                           "default: one page)")
      ->check(CLI::NonNegativeNumber);
  c_list->add_flag("--all", list.all, "Follow the pages to the end (with --limit N: at most N)");
  c_list->add_flag("--sweeps", list.sweeps, "List sweeps instead of jobs");

  auto* c_get = app.add_subcommand("get", "Show a job or sweep");
  c_get->add_option("id", id, "job-... or sweep-...")->required();
  auto* c_cancel = app.add_subcommand("cancel", "Cancel a job or sweep");
  c_cancel->add_option("id", id, "job-... or sweep-...")->required();

  CurveArgs curve;
  auto* c_curve = app.add_subcommand("curve", "Stored Q_D* against target radius, with the Benz-Asphaug fit");
  c_curve->add_option("--material", curve.material, "Target material")->required();
  c_curve->add_option("--speed", curve.speed, "Impact speed, m/s")->required()->check(CLI::PositiveNumber);
  c_curve->add_option("--angle", curve.angle, "Impact angle from head-on, degrees")
      ->required()
      ->check(CLI::Range(0.0, 89.999));
  c_curve->add_option("--particles", curve.particles, "Target resolution (0: all)")->check(CLI::NonNegativeNumber);
  c_curve->add_option("--tolerance", curve.tolerance, "Relative match of speed and angle (server default 1e-6)")
      ->check(CLI::PositiveNumber);
  c_curve->add_option("--plot", curve.plot, "Write an SVG plot with the BA99 and LS12 reference laws");

  ExportArgs exp;
  auto* c_export = app.add_subcommand("export", "Download a snapshot (HDF5) of a job");
  c_export->add_option("id", exp.id, "job-...")->required();
  c_export->add_option("--name", exp.name, "Snapshot name (from get; default: the latest)");
  c_export->add_option("--out", exp.out, "Output file or directory (default: the snapshot's name here)");

  RenderArgs render;
  auto* c_render = app.add_subcommand("render", "Density image of a snapshot file (from export)");
  c_render->add_option("snapshot", render.snapshot, "Snapshot HDF5 file")->required()->check(CLI::ExistingFile);
  c_render->add_option("--out", render.out, "Image file, .png or .ppm")->required();
  c_render->add_option("--axis", render.axis, "Line of sight")
      ->check(CLI::IsMember({"x", "y", "z"}))
      ->capture_default_str();
  c_render->add_option("--width", render.width, "Map width, pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  c_render->add_option("--slab", render.slab, "Only particles within W/2 of the centre of mass along the axis, m")
      ->check(CLI::PositiveNumber);
  c_render->add_option("--extent", render.extent, "Width of a square view around the centre of mass, m (default: all)")
      ->check(CLI::PositiveNumber);
  c_render->add_option("--projection", render.projection, "max (density along the line of sight) or column")
      ->check(CLI::IsMember({"max", "column"}))
      ->capture_default_str();
  c_render->add_option("--colormap", render.colormap, "inferno or viridis")
      ->check(CLI::IsMember({"inferno", "viridis"}))
      ->capture_default_str();
  c_render->add_option("--range", render.range, "Colour range LO,HI (kg/m^3, or kg/m^2 for column)")
      ->delimiter(',')
      ->expected(2);

  auto* c_version = app.add_subcommand("version", "Print the client version");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (const auto extra = app.remaining(); !extra.empty() && app.get_subcommands().empty()) {
      std::fprintf(stderr, "qdstar: unknown subcommand '%s' (qdstar --help lists them)\n", extra.front().c_str());
      return kExitUsage;
    }
    return app.exit(e) == 0 ? kExitOk : kExitUsage;  // help and --version exit 0
  }

  const Format f = format == "json" ? Format::kJson : Format::kTable;
  try {
    if (*c_version) return print_version(f);
    if (*c_render) return cmd_render(f, render);
    Connection conn(resolve_server_address(server), timeout, channel_credentials(tls), resolve_token(token));
    if (*c_submit) return cmd_submit(conn, f, submit);
    if (*c_sweep) return cmd_sweep(conn, f, sweep);
    if (*c_watch) return cmd_watch(conn, f, id);
    if (*c_list) return cmd_list(conn, f, list);
    if (*c_get) return cmd_get(conn, f, id);
    if (*c_cancel) return cmd_cancel(conn, f, id);
    if (*c_curve) return cmd_curve(conn, f, curve);
    if (*c_export) return cmd_export(conn, f, exp);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "qdstar: %s\n", e.what());
    return kExitUsage;
  } catch (const RpcError& e) {
    std::fprintf(stderr, "qdstar: %s\n", e.what());
    return kExitServer;
  } catch (const std::exception& e) {  // IoError and the unexpected
    std::fprintf(stderr, "qdstar: %s\n", e.what());
    return kExitIo;
  }
  return kExitUsage;
}
