// qdstar client: subcommands (gRPC calls, then output.hpp / watch.hpp / plot.hpp); export and render
// are in snapshot_commands.cpp.
#include "commands.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "files/atomic_file.hpp"
#include "output.hpp"
#include "plot.hpp"
#include "watch.hpp"

namespace qdstar::client {
namespace {

namespace fs = std::filesystem;

bool is_final(v1::State s) { return s == v1::COMPLETED || s == v1::FAILED || s == v1::CANCELLED; }

int exit_code_of(v1::State s) { return s == v1::COMPLETED ? kExitOk : kExitJobFailed; }

Json sweep_json(const v1::Sweep& s) {
  Json j = message_json(s);
  j["id"] = s.id();
  j["state"] = v1::State_Name(s.state());
  return j;
}

/// A stream that ended without error before a final state.
[[noreturn]] void ended_early(const Connection& c, const std::string& id, v1::State last) {
  throw RpcError(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                              "the watch stream of " + id + " ended while it was " + v1::State_Name(last)),
                 c.address());
}

/// A JSON Lines event: {"event": kind, then the fields of `body`}.
Json event_json(const char* kind, const Json& body) {
  Json e{{"event", kind}};
  for (const auto& [k, v] : body.items()) e[k] = v;
  return e;
}

/// How a watch shows its stream: bars on a terminal (-o table), plain lines in a log (-o table off a
/// terminal, on stderr), or JSON Lines events on stdout (-o json).
enum class WatchStyle { kBars, kLines, kJson };
WatchStyle watch_style(Format f) {
  if (f == Format::kJson) return WatchStyle::kJson;
  return terminal_of(stderr).tty ? WatchStyle::kBars : WatchStyle::kLines;
}

/// In a log, a running job's progress line at most this often (state changes and messages at once).
constexpr auto kLogProgressInterval = std::chrono::seconds(10);

int watch_job(Connection& c, Format f, const std::string& id) {
  grpc::ClientContext ctx;  // no deadline: a watch lasts as long as the job
  c.prepare(ctx, false);
  v1::WatchJobRequest req;
  req.set_id(id);
  auto reader = c.stub().WatchJob(&ctx, req);
  const WatchStyle style = watch_style(f);
  std::optional<LiveBlock> block;
  if (style == WatchStyle::kBars) block.emplace(stderr);
  v1::JobUpdate u;
  v1::Job last;
  bool any = false;
  std::chrono::steady_clock::time_point last_logged{};
  while (reader->Read(&u)) {
    const v1::State before = any ? last.state() : v1::STATE_UNSPECIFIED;
    any = true;
    last = u.job();
    if (style == WatchStyle::kBars) {
      for (const auto& m : u.messages()) block->print_above(id + ": " + m);
      const Terminal now = terminal_of(stderr);  // follows a resized window
      block->draw({bar_line(id, last.progress().fraction(), job_tail(last), now.columns, now.color)},
                  is_final(last.state()));
    } else if (style == WatchStyle::kLines) {
      if (last.state() != before) {
        std::fprintf(stderr, "%s: %s\n", id.c_str(), v1::State_Name(last.state()).c_str());
      }
      for (const auto& m : u.messages()) std::fprintf(stderr, "%s: %s\n", id.c_str(), m.c_str());
      const auto now = std::chrono::steady_clock::now();
      if (last.state() == v1::RUNNING && last.has_progress() &&
          (last_logged == std::chrono::steady_clock::time_point{} || now - last_logged >= kLogProgressInterval)) {
        std::fprintf(stderr, "%s: %s\n", id.c_str(), progress_text(last.progress()).c_str());
        last_logged = now;
      }
      std::fflush(stderr);
    } else {
      // Each update of a job's stream is a change (the server sends one per change of state or
      // progress, or with messages).
      Json j = job_json(last);
      if (!u.messages().empty()) j["messages"] = std::vector<std::string>(u.messages().begin(), u.messages().end());
      print_line(event_json("job", j));
    }
  }
  const grpc::Status status = reader->Finish();
  if (block) block->end();
  c.check(status);
  if (!any || !is_final(last.state())) ended_early(c, id, last.state());
  if (style != WatchStyle::kJson) print_text(job_details(last));
  if (last.state() != v1::COMPLETED) {
    std::fprintf(stderr, "qdstar: %s %s%s%s\n", id.c_str(), v1::State_Name(last.state()).c_str(),
                 last.error().empty() ? "" : ": ", last.error().c_str());
  }
  return exit_code_of(last.state());
}

int watch_sweep(Connection& c, Format f, const std::string& id) {
  grpc::ClientContext ctx;
  c.prepare(ctx, false);
  v1::WatchSweepRequest req;
  req.set_id(id);
  auto reader = c.stub().WatchSweep(&ctx, req);
  const WatchStyle style = watch_style(f);
  std::optional<LiveBlock> block;
  if (style == WatchStyle::kBars) block.emplace(stderr);
  v1::SweepUpdate u;
  v1::Sweep last;
  SweepChanges changes;
  bool any = false;
  while (reader->Read(&u)) {
    any = true;
    last = u.sweep();
    if (style == WatchStyle::kBars) {
      block->draw(sweep_lines(u, terminal_of(stderr)), is_final(last.state()));
      continue;
    }
    // Off a terminal only what changed: a search job's state or finished trials, the sweep's counts.
    const auto changed = changes.diff(u);
    if (style == WatchStyle::kLines) {
      for (const auto& line : sweep_change_lines(u, changed)) std::fprintf(stderr, "%s\n", line.c_str());
      std::fflush(stderr);
    } else {
      for (const auto& ch : changed) {
        print_line(ch.job != nullptr ? event_json("job", job_json(*ch.job)) : event_json("sweep", sweep_json(last)));
      }
    }
  }
  const grpc::Status status = reader->Finish();
  if (block) block->end();
  c.check(status);
  if (!any || !is_final(last.state())) ended_early(c, id, last.state());
  if (style != WatchStyle::kJson) print_text(sweep_details(last));
  if (last.state() != v1::COMPLETED) {
    std::fprintf(stderr, "qdstar: %s %s\n", id.c_str(), v1::State_Name(last.state()).c_str());
  } else if (last.failed() > 0 || last.cancelled() > 0) {
    std::fprintf(stderr, "qdstar: %s completed with %d failed and %d cancelled searches\n", id.c_str(), last.failed(),
                 last.cancelled());
  }
  return exit_code_of(last.state());
}

void print_job(Format f, const v1::Job& job, std::optional<bool> existing = std::nullopt) {
  if (f == Format::kJson) {
    Json j = job_json(job);
    if (existing) j["existing"] = *existing;
    print_line(j);
  } else {
    print_text(job_details(job));
  }
}

void print_sweep(Format f, const v1::Sweep& sweep, std::optional<bool> existing = std::nullopt) {
  if (f == Format::kJson) {
    Json j = sweep_json(sweep);
    if (existing) j["existing"] = *existing;
    print_line(j);
  } else {
    print_text(sweep_details(sweep));
  }
}

}  // namespace

bool is_sweep_id(const std::string& id) {
  if (id.rfind("job-", 0) == 0) return false;
  if (id.rfind("sweep-", 0) == 0) return true;
  throw UsageError("'" + id + "' is neither a job id (job-...) nor a sweep id (sweep-...)");
}

int cmd_submit(Connection& c, Format f, const SubmitArgs& a) {
  v1::SubmitJobRequest req;
  parse_json_message(read_input_file(a.scene_path), *req.mutable_scene(),
                     "invalid scene " + (a.scene_path == "-" ? std::string("<stdin>") : a.scene_path));
  req.set_idempotency_key(a.key);
  req.set_priority(a.priority);
  for (const auto& [k, v] : parse_labels(a.labels)) (*req.mutable_labels())[k] = v;
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::SubmitJobResponse resp;
  c.check(c.stub().SubmitJob(&ctx, req, &resp));
  print_job(f, resp.job(), resp.existing());
  if (resp.existing()) {
    std::fprintf(stderr, "qdstar: %s exists already (same scene or idempotency key)\n", resp.job().id().c_str());
  }
  return a.watch ? watch_job(c, f, resp.job().id()) : kExitOk;
}

int cmd_sweep(Connection& c, Format f, const SweepArgs& a) {
  v1::SubmitSweepRequest req;
  if (!a.file.empty()) {
    parse_json_message(read_input_file(a.file), req,
                       "invalid sweep " + (a.file == "-" ? std::string("<stdin>") : a.file));
  } else {
    std::string missing;
    if (a.radii.empty()) missing += " --radii";
    if (a.materials.empty()) missing += " --materials";
    if (a.speeds.empty()) missing += " --speeds";
    if (a.angles.empty()) missing += " --angles";
    if (a.particles.empty()) missing += " --particles";
    if (!missing.empty()) throw UsageError("sweep: give --file SWEEP.json or the grid (missing" + missing + ")");
    auto& g = *req.mutable_grid();
    for (const auto& r : a.radii) g.add_target_radii(parse_length(r, "--radii"));
    for (const auto& m : a.materials) g.add_materials(m);
    for (const double v : a.speeds) g.add_speeds(v);
    for (const double x : a.angles) g.add_angles_degrees(x);
    for (const auto n : a.particles) g.add_particles(n);
    g.set_impactor_material(a.impactor_material);
    if (a.max_runs) g.set_max_runs(*a.max_runs);
  }
  // Options given on the command line override the file's.
  if (!a.name.empty()) req.set_name(a.name);
  if (!a.key.empty()) req.set_idempotency_key(a.key);
  if (a.priority) req.set_priority(*a.priority);
  for (const auto& [k, v] : parse_labels(a.labels)) (*req.mutable_labels())[k] = v;
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::SubmitSweepResponse resp;
  c.check(c.stub().SubmitSweep(&ctx, req, &resp));
  print_sweep(f, resp.sweep(), resp.existing());
  if (resp.existing()) {
    std::fprintf(stderr, "qdstar: %s exists already (same idempotency key)\n", resp.sweep().id().c_str());
  }
  return a.watch ? watch_sweep(c, f, resp.sweep().id()) : kExitOk;
}

int cmd_watch(Connection& c, Format f, const std::string& id) {
  return is_sweep_id(id) ? watch_sweep(c, f, id) : watch_job(c, f, id);
}

int cmd_list(Connection& c, Format f, const ListArgs& a) {
  // No --limit: one page; --limit N: at most N, over as many pages as it takes; --limit 0 or --all:
  // every page (--all --limit N: at most N).
  const int limit = a.limit.value_or(0);
  const bool follow = a.all || a.limit.has_value();
  const int page_size = limit > 0 ? std::min(limit, 1000) : 0;
  std::string token;
  bool more = false;
  const auto enough = [&](int n) { return limit > 0 && n >= limit; };
  if (a.sweeps) {
    if (!a.kind.empty() || !a.sweep_id.empty() || !a.parent_id.empty() || !a.labels.empty()) {
      throw UsageError("list --sweeps takes only --state, --limit and --all");
    }
    std::vector<v1::Sweep> sweeps;
    do {
      v1::ListSweepsRequest req;
      for (const auto& s : a.states) req.add_states(parse_state(s));
      req.set_page_size(page_size);
      req.set_page_token(token);
      grpc::ClientContext ctx;
      c.prepare(ctx);
      v1::ListSweepsResponse resp;
      c.check(c.stub().ListSweeps(&ctx, req, &resp));
      for (const auto& s : resp.sweeps()) {
        if (!enough(static_cast<int>(sweeps.size()))) sweeps.push_back(s);
      }
      token = resp.next_page_token();
      more = !token.empty();
    } while (follow && more && !enough(static_cast<int>(sweeps.size())));
    if (f == Format::kJson) {
      for (const auto& s : sweeps) print_line(sweep_json(s));
    } else if (!sweeps.empty()) {
      print_text(sweeps_table(sweeps));
    }
    if (sweeps.empty()) std::fprintf(stderr, "qdstar: no sweeps\n");
  } else {
    std::vector<v1::Job> jobs;
    const auto labels = parse_labels(a.labels);
    do {
      v1::ListJobsRequest req;
      for (const auto& s : a.states) req.add_states(parse_state(s));
      req.set_kind(a.kind);
      req.set_sweep_id(a.sweep_id);
      req.set_parent_id(a.parent_id);
      for (const auto& [k, v] : labels) (*req.mutable_labels())[k] = v;
      req.set_page_size(page_size);
      req.set_page_token(token);
      grpc::ClientContext ctx;
      c.prepare(ctx);
      v1::ListJobsResponse resp;
      c.check(c.stub().ListJobs(&ctx, req, &resp));
      for (const auto& j : resp.jobs()) {
        if (!enough(static_cast<int>(jobs.size()))) jobs.push_back(j);
      }
      token = resp.next_page_token();
      more = !token.empty();
    } while (follow && more && !enough(static_cast<int>(jobs.size())));
    if (f == Format::kJson) {
      for (const auto& j : jobs) print_line(job_json(j));
    } else if (!jobs.empty()) {
      print_text(jobs_table(jobs));
    }
    if (jobs.empty()) std::fprintf(stderr, "qdstar: no jobs\n");
  }
  if (more && !follow) std::fprintf(stderr, "qdstar: more results: --all lists them all\n");
  return kExitOk;
}

int cmd_get(Connection& c, Format f, const std::string& id) {
  grpc::ClientContext ctx;
  c.prepare(ctx);
  if (is_sweep_id(id)) {
    v1::GetSweepRequest req;
    req.set_id(id);
    v1::Sweep sweep;
    c.check(c.stub().GetSweep(&ctx, req, &sweep));
    print_sweep(f, sweep);
  } else {
    v1::GetJobRequest req;
    req.set_id(id);
    v1::Job job;
    c.check(c.stub().GetJob(&ctx, req, &job));
    print_job(f, job);
  }
  return kExitOk;
}

int cmd_cancel(Connection& c, Format f, const std::string& id) {
  grpc::ClientContext ctx;
  c.prepare(ctx);
  if (is_sweep_id(id)) {
    v1::CancelSweepRequest req;
    req.set_id(id);
    v1::Sweep sweep;
    c.check(c.stub().CancelSweep(&ctx, req, &sweep));
    print_sweep(f, sweep);
  } else {
    v1::CancelJobRequest req;
    req.set_id(id);
    v1::Job job;
    c.check(c.stub().CancelJob(&ctx, req, &job));
    print_job(f, job);
  }
  return kExitOk;
}

int cmd_curve(Connection& c, Format f, const CurveArgs& a) {
  if (!a.plot.empty() && fs::path(a.plot).extension() != ".svg") {
    throw UsageError("--plot " + a.plot + ": the plot is SVG, use a .svg file name");
  }
  v1::QueryCurveRequest req;
  req.set_material(a.material);
  req.set_speed(a.speed);
  req.set_angle_degrees(a.angle);
  req.set_particles(a.particles);
  if (a.tolerance) req.set_tolerance(*a.tolerance);
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::QdstarCurve curve;
  c.check(c.stub().QueryCurve(&ctx, req, &curve));
  if (f == Format::kJson) {
    v1::QdstarCurve shown = curve;
    shown.clear_references();  // samples for the plot, not stored data
    print_line(message_json(shown));
  } else {
    char head[160];
    std::snprintf(head, sizeof head, "Q_D* of %s targets at %.4g m/s, %.3g deg%s: %d point(s)\n", a.material.c_str(),
                  a.speed, a.angle, a.particles > 0 ? (", " + std::to_string(a.particles) + " particles").c_str() : "",
                  curve.points_size());
    print_text(head + curve_table(curve));
  }
  if (!a.plot.empty()) {
    files::write_file_atomic(a.plot, curve_svg(curve, req));
    std::fprintf(stderr, "qdstar: wrote %s\n", a.plot.c_str());
  }
  return kExitOk;
}

}  // namespace qdstar::client
