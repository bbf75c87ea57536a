// A QdstarService with canned answers, for tests/client/cli_test.py: listens on 127.0.0.1 (a free
// port, printed as the first line on stdout) until its standard input closes.
//   job-0000000000000001  COMPLETED search with a summary and a snapshot of 2.5 MiB (bytes i % 251)
//   job-0000000000000002  FAILED; job-0000000000000003 COMPLETED, its snapshot stream stops half way
//   job-0000000000000004  its watch ends with UNAVAILABLE (a draining server)
//   job-00000000000000aa  what SubmitJob returns; existing when the key is "dup"
//   sweep-0000000000000001 COMPLETED sweep of two searches; ListJobs: five jobs, two a page.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "qdstar/v1/service.grpc.pb.h"

namespace {

using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;
namespace v1 = qdstar::v1;

constexpr const char* kJob1 = "job-0000000000000001";
constexpr const char* kJob2 = "job-0000000000000002";
constexpr const char* kJob3 = "job-0000000000000003";
constexpr const char* kJob4 = "job-0000000000000004";
constexpr const char* kSubmitted = "job-00000000000000aa";
constexpr const char* kSweep = "sweep-0000000000000001";
constexpr long long kSnapshotBytes = 2621440;

v1::Job job(const std::string& id) {
  v1::Job j;
  j.set_id(id);
  j.set_kind("qdstar");
  j.set_scene_hash("feed");
  j.set_particles(20000);
  j.set_priority(1);
  j.mutable_created_at()->set_seconds(1700000000);
  auto* q = j.mutable_scene()->mutable_qdstar();
  q->mutable_target()->set_radius(1e4);
  q->mutable_target()->set_material("basalt");
  q->set_speed(3000);
  q->set_angle_degrees(45);
  if (id == kJob1 || id == kJob3) {
    j.set_state(v1::COMPLETED);
    j.mutable_progress()->set_fraction(1);
    auto& f = *j.mutable_summary()->mutable_fields();
    f["ok"].set_bool_value(true);
    f["qdstar"].set_number_value(12345.0);
    f["largest_remnant_mass_fraction"].set_number_value(0.5);
    for (const double q_value : {1e4, 1.5e4}) {
      auto& run = *f["runs"].mutable_list_value()->add_values()->mutable_struct_value()->mutable_fields();
      run["q"].set_number_value(q_value);
      run["largest_remnant_mass_fraction"].set_number_value(q_value < 1.2e4 ? 0.6 : 0.4);
    }
    j.add_snapshots("snapshot_0001.hdf5");
    auto* e = j.add_events();
    e->set_kind("state");
    e->set_message("COMPLETED");
  } else if (id == kJob2) {
    j.set_state(v1::FAILED);
    j.set_error("dt collapsed");
  } else {
    j.set_state(v1::RUNNING);
  }
  return j;
}

v1::Job running(const std::string& id, double fraction) {
  v1::Job j = job(id);
  j.clear_summary();
  j.clear_events();
  j.set_state(v1::RUNNING);
  auto* p = j.mutable_progress();
  p->set_fraction(fraction);
  p->set_phase("search");
  p->set_trials_done(2);
  p->set_eta_seconds(60);
  return j;
}

bool known(const std::string& id) {
  return id == kJob1 || id == kJob2 || id == kJob3 || id == kJob4 || id == kSubmitted;
}

Status not_found(const std::string& id) { return {StatusCode::NOT_FOUND, "no job " + id}; }

v1::Sweep sweep(v1::State state) {
  v1::Sweep s;
  s.set_id(kSweep);
  s.set_name("grid");
  s.set_state(state);
  s.add_job_ids(kJob1);
  s.add_job_ids(kJob3);
  s.set_points(2);
  s.set_completed(state == v1::COMPLETED ? 2 : 0);
  s.set_fraction(state == v1::COMPLETED ? 1.0 : 0.5);
  return s;
}

class FakeService final : public v1::QdstarService::Service {
 public:
  Status SubmitJob(ServerContext*, const v1::SubmitJobRequest* req, v1::SubmitJobResponse* resp) override {
    if (req->scene().has_collision() && !(req->scene().collision().speed() > 0)) {
      return {StatusCode::INVALID_ARGUMENT, "collision.speed: must be > 0 and <= 1e5 m/s"};
    }
    v1::Job j = running(kSubmitted, 0);
    j.set_state(v1::QUEUED);
    *j.mutable_scene() = req->scene();
    j.set_priority(req->priority());
    j.set_idempotency_key(req->idempotency_key());
    *j.mutable_labels() = req->labels();
    *resp->mutable_job() = j;
    resp->set_existing(req->idempotency_key() == "dup");
    return Status::OK;
  }

  Status GetJob(ServerContext*, const v1::GetJobRequest* req, v1::Job* resp) override {
    if (!known(req->id())) return not_found(req->id());
    *resp = job(req->id());
    return Status::OK;
  }

  Status ListJobs(ServerContext*, const v1::ListJobsRequest* req, v1::ListJobsResponse* resp) override {
    if (req->kind() == "nothing") return Status::OK;
    const int size = req->page_size() > 0 ? req->page_size() : 2;
    const int start = req->page_token().empty() ? 0 : std::stoi(req->page_token());
    for (int i = start; i < std::min(start + size, 5); ++i) {
      v1::Job j = running("job-00000000000000b" + std::to_string(i), 0.1 * i);
      if (!req->labels().empty()) *j.mutable_labels() = req->labels();  // echoes the filter
      *resp->add_jobs() = j;
    }
    if (start + size < 5) resp->set_next_page_token(std::to_string(start + size));
    return Status::OK;
  }

  Status CancelJob(ServerContext*, const v1::CancelJobRequest* req, v1::Job* resp) override {
    if (!known(req->id())) return not_found(req->id());
    if (req->id() != kSubmitted) return {StatusCode::FAILED_PRECONDITION, req->id() + " has finished"};
    *resp = running(kSubmitted, 0);
    resp->set_state(v1::CANCELLED);
    resp->set_error("cancelled by the user");
    return Status::OK;
  }

  Status WatchJob(ServerContext*, const v1::WatchJobRequest* req, grpc::ServerWriter<v1::JobUpdate>* w) override {
    const std::string& id = req->id();
    if (!known(id)) return not_found(id);
    v1::JobUpdate u;
    for (const double f : {0.25, 0.75}) {
      *u.mutable_job() = running(id, f);
      u.clear_messages();
      if (f < 0.5) u.add_messages("trial 1: M_lr/M_t = 0.6");
      w->Write(u);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (id == kJob4) return {StatusCode::UNAVAILABLE, "server draining"};
    u.clear_messages();
    *u.mutable_job() = id == kSubmitted ? job(kJob1) : job(id);
    u.mutable_job()->set_id(id);
    w->Write(u);
    return Status::OK;
  }

  Status SubmitSweep(ServerContext*, const v1::SubmitSweepRequest* req, v1::SubmitSweepResponse* resp) override {
    v1::Sweep s = sweep(v1::QUEUED);
    s.set_name(req->name());
    if (req->has_grid()) {
      const auto& g = req->grid();
      s.set_points(g.target_radii_size() * g.materials_size() * g.speeds_size() * g.angles_degrees_size() *
                   g.particles_size());
    } else {
      s.set_points(req->list().scenes_size());
    }
    s.set_priority(req->priority());
    *resp->mutable_sweep() = s;
    return Status::OK;
  }

  Status GetSweep(ServerContext*, const v1::GetSweepRequest* req, v1::Sweep* resp) override {
    if (req->id() != kSweep) return {StatusCode::NOT_FOUND, "no sweep " + req->id()};
    *resp = sweep(v1::COMPLETED);
    return Status::OK;
  }

  Status ListSweeps(ServerContext*, const v1::ListSweepsRequest*, v1::ListSweepsResponse* resp) override {
    *resp->add_sweeps() = sweep(v1::COMPLETED);
    return Status::OK;
  }

  Status CancelSweep(ServerContext*, const v1::CancelSweepRequest* req, v1::Sweep*) override {
    return {StatusCode::FAILED_PRECONDITION, req->id() + " has finished"};
  }

  Status WatchSweep(ServerContext*, const v1::WatchSweepRequest* req, grpc::ServerWriter<v1::SweepUpdate>* w) override {
    if (req->id() != kSweep) return {StatusCode::NOT_FOUND, "no sweep " + req->id()};
    v1::SweepUpdate u;
    *u.mutable_sweep() = sweep(v1::RUNNING);
    *u.add_jobs() = running(kJob1, 0.5);
    *u.add_jobs() = running(kJob3, 0.5);
    w->Write(u);
    // The same again with only a trial's fraction moved (the server repeats the whole sweep whenever
    // any trial's progress moves): nothing for the client to print.
    *u.mutable_jobs(0) = running(kJob1, 0.6);
    u.mutable_sweep()->set_fraction(0.55);
    w->Write(u);
    u.Clear();
    *u.mutable_sweep() = sweep(v1::COMPLETED);
    *u.add_jobs() = job(kJob1);
    *u.add_jobs() = job(kJob3);
    w->Write(u);
    return Status::OK;
  }

  Status QueryCurve(ServerContext*, const v1::QueryCurveRequest* req, v1::QdstarCurve* resp) override {
    if (req->material().empty()) return {StatusCode::INVALID_ARGUMENT, "material: required"};
    for (const double r : {1e3, 1e4, 1e5}) {
      auto* p = resp->add_points();
      p->set_target_radius(r);
      p->set_qdstar(3e-5 * 2700 * std::pow(100 * r, 1.3));
      p->set_qdstar_uncertainty(0.1 * p->qdstar());
      p->set_q_rd_star(0.9 * p->qdstar());
      p->set_particles(20000);
      p->set_status(r < 5e4 ? "converged" : "resolution-limited");
      p->set_runs(6);
      p->set_job_id(kJob1);
      p->set_material(req->material());
    }
    auto* f = resp->mutable_fit();
    f->set_terms("gravity");
    f->set_b_coefficient(3e-5);
    f->set_rho0(2700);
    f->set_b(1.3);
    return Status::OK;
  }

  Status FetchSnapshot(ServerContext*, const v1::FetchSnapshotRequest* req,
                       grpc::ServerWriter<v1::SnapshotChunk>* w) override {
    if (req->job_id() != kJob1 && req->job_id() != kJob3) return not_found(req->job_id());
    if (!req->name().empty() && req->name() != "snapshot_0001.hdf5") {
      return {StatusCode::NOT_FOUND, "no snapshot " + req->name()};
    }
    const long long stop = req->job_id() == kJob1 ? kSnapshotBytes : kSnapshotBytes / 2;
    const long long chunk = 1 << 20;
    for (long long offset = 0; offset < stop; offset += chunk) {
      v1::SnapshotChunk c;
      c.set_name("snapshot_0001.hdf5");
      c.set_total_size(kSnapshotBytes);
      c.set_offset(offset);
      std::string data;
      for (long long i = offset; i < std::min(offset + chunk, stop); ++i) data.push_back(static_cast<char>(i % 251));
      c.set_data(data);
      if (!w->Write(c)) break;
    }
    return Status::OK;
  }
};

}  // namespace

int main() {
  FakeService service;
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  const auto server = builder.BuildAndStart();
  if (!server || port == 0) {
    std::fprintf(stderr, "fake server: cannot listen\n");
    return 1;
  }
  std::printf("%d\n", port);
  std::fflush(stdout);
  while (std::cin.get() != EOF) {
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  return 0;
}
