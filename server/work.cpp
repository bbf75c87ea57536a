// qdstar server: `qdstard work` (see work.hpp).
#include "work.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "files/atomic_file.hpp"
#include "records.hpp"
#include "runner.hpp"
#include "storage/disk_body_cache.hpp"
#include "storage/store.hpp"

namespace qdstar::server {
namespace {

std::string dump(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

/// A job id as the server makes them: "job-" and 16 hex digits (it names a folder).
bool valid_job_id(const std::string& id) {
  if (id.size() != 20 || id.rfind("job-", 0) != 0) return false;
  for (std::size_t i = 4; i < id.size(); ++i)
    if (!std::isxdigit(static_cast<unsigned char>(id[i]))) return false;
  return true;
}

}  // namespace

void write_work_file(const std::filesystem::path& job_dir, const AttemptInput& in) {
  files::write_file_atomic(job_dir / "work.json",
                           dump({{"id", in.id}, {"scene_json", in.scene_json}, {"checkpoint", in.checkpoint},
                                 {"threads", in.threads}, {"checkpoint_seconds", in.checkpoint_seconds}}) + "\n");
}

AttemptInput read_work_file(const std::filesystem::path& data, const std::string& id) {
  const auto path = data / "jobs" / id / "work.json";
  const auto text = files::read_file(path);
  if (!text) throw std::runtime_error("cannot read " + path.string());
  const auto j = nlohmann::json::parse(*text, nullptr, false);
  auto str = [&](const char* k) {
    if (!j.contains(k) || !j[k].is_string()) throw std::runtime_error(path.string() + ": no string \"" + k + "\"");
    return j[k].get<std::string>();
  };
  if (!j.is_object()) throw std::runtime_error(path.string() + ": not a JSON object");
  AttemptInput in;
  in.id = str("id");
  if (in.id != id) throw std::runtime_error(path.string() + ": written for job " + in.id.substr(0, 64) + ", not " + id);
  in.scene_json = str("scene_json");
  in.checkpoint = str("checkpoint");
  in.data = data;
  if (j.contains("threads") && j["threads"].is_number_integer()) in.threads = std::max(1, j["threads"].get<int>());
  if (j.contains("checkpoint_seconds") && j["checkpoint_seconds"].is_number())
    in.checkpoint_seconds = j["checkpoint_seconds"].get<double>();
  return in;
}

void write_end_file(const std::filesystem::path& job_dir, const AttemptOutcome& out) {
  nlohmann::json summary = out.summary.empty() ? nlohmann::json(nullptr) : nlohmann::json::parse(out.summary, nullptr, false);
  files::write_file_atomic(job_dir / "end.json",
                           dump({{"state", out.stopped ? "STOPPED" : out.state},
                                 {"error", out.error},
                                 {"ran", out.ran},
                                 {"observed", out.observed},
                                 {"progress", progress_to_json(out.progress)},
                                 {"wall_seconds", out.wall_seconds},
                                 {"particle_updates", out.particle_updates},
                                 {"summary", summary}}) + "\n");
}

std::optional<AttemptOutcome> read_end_file(const std::filesystem::path& job_dir) {
  const auto text = files::read_file(job_dir / "end.json");
  if (!text) return std::nullopt;
  const auto j = nlohmann::json::parse(*text, nullptr, false);
  if (!j.is_object() || !j.contains("state") || !j["state"].is_string()) return std::nullopt;
  AttemptOutcome out;
  const std::string state = j["state"].get<std::string>();
  out.stopped = state == "STOPPED";
  out.state = out.stopped ? storage::kFailed : state;
  if (j.contains("error") && j["error"].is_string()) out.error = j["error"].get<std::string>();
  out.ran = j.value("ran", false);
  out.observed = j.value("observed", false);
  if (j.contains("progress") && j["progress"].is_string()) out.progress = progress_from_json(j["progress"].get<std::string>());
  out.wall_seconds = j.value("wall_seconds", -1.0);
  out.particle_updates = j.value("particle_updates", std::int64_t{0});
  if (j.contains("summary") && j["summary"].is_object()) out.summary = dump(j["summary"]);
  return out;
}

int cmd_work(const std::filesystem::path& data, const std::string& id) {
  if (!valid_job_id(id)) {
    std::fprintf(stderr, "qdstard work: --job %s: expected a job id (job- and 16 hex digits)\n", id.substr(0, 64).c_str());
    return kExitUsage;
  }
  const auto dir = data / "jobs" / id;
  AttemptInput in;
  try {
    in = read_work_file(data, id);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard work: %s\n", e.what());
    AttemptOutcome out;
    out.state = storage::kFailed;
    out.error = std::string("the worker could not start: ") + e.what();
    try {
      write_end_file(dir, out);
    } catch (const std::exception&) {
      // the folder is not there or not writable: the server sees the Slurm job end without end.json
    }
    return kExitIo;
  }
  std::error_code ec;
  std::filesystem::remove(dir / "end.json", ec);  // an earlier attempt's
  // The job's own checkpoint, if an earlier attempt wrote one (Slurm's requeue runs the same
  // work.json again): run_attempt checks that it is this job's and usable.
  if (std::filesystem::is_regular_file(dir / "checkpoint.h5", ec))
    in.checkpoint = (std::filesystem::path("jobs") / id / "checkpoint.h5").string();
  install_stop_handlers();
  JournalSink sink(dir);
  storage::DiskBodyCache bodies(data / "bodies");
  const AttemptOutcome out = run_attempt(in, sink, bodies, [] { return stop_requested(); });
  try {
    write_end_file(dir, out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard work: %s: %s\n", id.c_str(), e.what());
    return kExitIo;
  }
  if (out.stopped) {
    std::fprintf(stderr, "qdstard work: %s: stopped by a signal; run it again to resume from its checkpoint\n", id.c_str());
    return kExitInterrupted;
  }
  std::fprintf(stderr, "qdstard work: %s: %s%s%s\n", id.c_str(), out.state.c_str(), out.error.empty() ? "" : ": ", out.error.c_str());
  return kExitOk;
}

}  // namespace qdstar::server
