// qdstar server: stored records <-> service messages.
#include "records.hpp"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <cmath>

#include "convert.hpp"
#include "core/error.hpp"

namespace qdstar::server {
namespace {

namespace pb = google::protobuf;

pb::Timestamp timestamp_ms(std::int64_t ms) { return pb::util::TimeUtil::MillisecondsToTimestamp(ms); }

}  // namespace

std::string scene_kind(const v1::Scene& scene) {
  if (scene.problem_case() == v1::Scene::PROBLEM_NOT_SET) return "";
  const auto* f = v1::Scene::descriptor()->FindFieldByNumber(static_cast<int>(scene.problem_case()));
  return f ? std::string(f->name()) : "";
}

std::int64_t scene_particles(const v1::Scene& s) {
  try {
    return scene::estimated_particles(to_engine(s));  // the engine's defaults, not a copy of them
  } catch (const InvalidInput&) {
    return 0;  // no problem set, or an enum number that does not exist: refused by validation
  }
}

v1::State state_of(const std::string& name) {
  v1::State s = v1::STATE_UNSPECIFIED;
  v1::State_Parse(name, &s);
  return s;
}

std::string state_name(v1::State s) { return v1::State_Name(s); }

std::string progress_to_json(const v1::Progress& p) {
  std::string out;
  pb::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  (void)pb::util::MessageToJsonString(p, &out, o);
  return out;
}

v1::Progress progress_from_json(const std::string& json) {
  v1::Progress p;
  if (!json.empty()) (void)pb::util::JsonStringToMessage(json, &p);
  return p;
}

v1::Job to_proto(const storage::JobRecord& r, bool summary, const std::vector<storage::EventRecord>* events) {
  v1::Job j;
  j.set_id(r.id);
  j.set_state(state_of(r.state));
  j.set_kind(r.kind);
  (void)pb::util::JsonStringToMessage(r.scene_json, j.mutable_scene());
  j.set_scene_hash(r.scene_hash);
  j.set_idempotency_key(r.idempotency_key);
  j.set_owner(r.owner);
  j.set_priority(r.priority);
  for (const auto& [k, v] : r.labels) (*j.mutable_labels())[k] = v;
  j.set_parent_id(r.parent_id);
  j.set_sweep_id(r.sweep_id);
  if (r.created_ms) *j.mutable_created_at() = timestamp_ms(r.created_ms);
  if (r.started_ms) *j.mutable_started_at() = timestamp_ms(r.started_ms);
  if (r.finished_ms) *j.mutable_finished_at() = timestamp_ms(r.finished_ms);
  if (!r.progress_json.empty()) *j.mutable_progress() = progress_from_json(r.progress_json);
  j.set_error(r.error);
  j.set_attempts(r.attempts);
  if (r.attempts > 0 || r.slurm_submissions > 0) j.set_executor(r.executor);
  j.set_slurm_job_id(r.slurm_job_id);
  j.set_slurm_submissions(r.slurm_submissions);
  if (summary && !r.summary_json.empty()) (void)pb::util::JsonStringToMessage(r.summary_json, j.mutable_summary());
  for (const auto& s : r.snapshots) {
    const std::string name = std::filesystem::path(s).filename().string();
    if (std::find(j.snapshots().begin(), j.snapshots().end(), name) == j.snapshots().end()) j.add_snapshots(name);
  }
  if (events)
    for (const auto& e : *events) {
      auto* ev = j.add_events();
      *ev->mutable_time() = timestamp_ms(e.time_ms);
      ev->set_kind(e.kind);
      ev->set_message(e.message);
    }
  j.set_particles(r.particles);
  return j;
}

v1::Sweep to_proto(const storage::SweepRecord& r, const std::vector<storage::JobRecord>& jobs) {
  v1::Sweep s;
  s.set_id(r.id);
  s.set_name(r.name);
  s.set_state(state_of(r.state));
  for (const auto& id : r.job_ids) s.add_job_ids(id);
  s.set_points(static_cast<int>(r.job_ids.size()));
  double fraction = 0;
  for (const auto& j : jobs) {
    if (j.state == storage::kCompleted) s.set_completed(s.completed() + 1);
    if (j.state == storage::kFailed) s.set_failed(s.failed() + 1);
    if (j.state == storage::kCancelled) s.set_cancelled(s.cancelled() + 1);
    fraction += storage::is_final_state(j.state) ? 1.0 : progress_from_json(j.progress_json).fraction();
  }
  s.set_fraction(jobs.empty() ? 0.0 : fraction / static_cast<double>(jobs.size()));
  if (r.created_ms) *s.mutable_created_at() = timestamp_ms(r.created_ms);
  if (r.finished_ms) *s.mutable_finished_at() = timestamp_ms(r.finished_ms);
  for (const auto& [k, v] : r.labels) (*s.mutable_labels())[k] = v;
  s.set_priority(r.priority);
  s.set_idempotency_key(r.idempotency_key);
  s.set_owner(r.owner);
  return s;
}

}  // namespace qdstar::server
