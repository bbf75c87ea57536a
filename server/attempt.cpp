// qdstar server: one attempt at a job (see attempt.hpp).
#include "attempt.hpp"

#include <cstdio>
#include <optional>

#include <nlohmann/json.hpp>

#include "convert.hpp"
#include "core/error.hpp"
#include "files/disk.hpp"
#include "observer.hpp"
#include "storage/checkpoint_io.hpp"
#include "storage/summary.hpp"
#include "storage/store.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace qdstar::server {

AttemptOutcome run_attempt(const AttemptInput& in, JobSink& sink, sim::BodyCache& bodies, const std::function<bool()>& stop) {
  AttemptOutcome out;
  const auto dir = in.data / "jobs" / in.id;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::optional<sim::Checkpoint> resume;
  if (!in.checkpoint.empty()) {
    try {
      resume = storage::read_checkpoint_hdf5(in.data / in.checkpoint);
    } catch (const std::exception& e) {
      sink.event(std::string("checkpoint unreadable, starting from t = 0: ") + e.what());
    }
    // Written for another job (a file copied over this one's): as unusable as an unreadable one.
    // Checkpoints of versions before the job id was recorded carry none and are taken as this job's.
    if (resume)
      if (const auto it = resume->strings.find("server.job_id"); it != resume->strings.end() && it->second != in.id) {
        sink.event("checkpoint not usable (written by " + it->second.substr(0, 64) + ", not this job), starting from t = 0");
        resume.reset();
      }
  }
  // Snapshots already written by earlier attempts stay; new ones continue the numbering.
  std::size_t first_snapshot = 0;
  if (resume)
    if (const auto it = resume->scalars.find("server.snapshots"); it != resume->scalars.end())
      first_snapshot = static_cast<std::size_t>(it->second);

  std::optional<JobObserver> obs;
  sim::Result result;
  try {
    scene::Scene sc = stored_scene(in.scene_json);
    sc.solver.threads = in.threads;
    obs.emplace(sink, ObservedJob{in.id, in.scene_json, in.data, dir, in.checkpoint_seconds}, stop, first_snapshot);
    // A checkpoint the engine cannot use (another driver, or the layout of an older version after an
    // upgrade) costs the job its progress, not its result: it starts again from t = 0.
    if (resume)
      if (const std::string why = sim::resume_refusal(sc, *resume); !why.empty()) {
        sink.event("checkpoint not usable (" + why + "), starting from t = 0");
        resume.reset();
      }
    result = sim::run(sc, *obs, bodies, resume ? &*resume : nullptr);
    out.ran = true;
  } catch (const InvalidInput& e) {
    out.error = std::string("invalid scene: ") + e.what();
  } catch (const std::exception& e) {
    out.error = std::string("internal error: ") + e.what();
  }
  out.state = storage::kCompleted;
  if (obs && obs->error()) {
    // The observer stopped the run (a snapshot it could not write): the summary says so, not "cancelled".
    out.state = storage::kFailed;
    out.error = *obs->error();
    result.ok = false;
    result.error = out.error;
  } else if (!out.ran) {
    out.state = storage::kFailed;
  } else if (!result.ok) {
    out.state = storage::kFailed;
    out.error = result.error.empty() ? "run failed (no reason given)" : result.error;
  }
  out.stopped = out.state != storage::kCompleted && stop();
  if (out.ran) {
    try {
      nlohmann::json scene_json = nlohmann::json::parse(in.scene_json, nullptr, false);
      auto s = storage::make_summary(result, obs ? obs->last_snapshot() : "", scene_json, QDSTAR_VERSION);
      s["job_id"] = in.id;
      out.summary = s.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      // The store holds the summary too: a summary.json the disk has no room for costs no result.
      try {
        storage::write_summary(dir / "summary.json", s);
      } catch (const std::exception& e) {
        const std::string full = files::no_space(dir);
        std::fprintf(stderr, "qdstard: %s: summary.json not written: %s\n", in.id.c_str(), (full.empty() ? e.what() : full).c_str());
      }
    } catch (const std::exception& e) {
      out.state = storage::kFailed;
      out.error = std::string("writing the result: ") + e.what();
    }
    out.wall_seconds = result.wall_seconds;
    out.particle_updates = result.steps * result.particles;
  }
  if (obs) {
    out.observed = true;
    out.progress = obs->progress();
  }
  return out;
}

}  // namespace qdstar::server
