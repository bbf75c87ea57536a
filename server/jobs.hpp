// qdstar server: the job manager of `qdstard serve`. It owns the store (DATA/qdstar.sqlite), the
// worker threads that run collision (and other) jobs, the scheduling of Q_D* searches as trial jobs,
// checkpoints (DATA/jobs/ID/checkpoint.h5), snapshots (DATA/jobs/ID/snapshot_NNNN.hdf5 + XDMF) and the
// hub that wakes watch streams. RPC handlers (service.cpp) only call the methods here, which never
// run a simulation on the caller's thread.
//
// Job states: QUEUED -> RUNNING -> COMPLETED | FAILED | CANCELLED; a drain or a crash puts RUNNING
// jobs back to QUEUED, and they resume from their last checkpoint.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/support/status.h>

#include "qdstar/v1/service.pb.h"
#include "attempt.hpp"
#include "folder_watch.hpp"
#include "metrics.hpp"
#include "sim/bodies.hpp"
#include "storage/store.hpp"

namespace qdstar::server {

struct ServeConfig {
  std::filesystem::path data = "qdstar-data";  ///< data directory
  std::string listen = "127.0.0.1:50051";
  int workers = 1;                    ///< worker threads (jobs run at once)
  int threads_per_job = 0;            ///< OpenMP threads per job; 0 = cores / workers
  std::int64_t max_particles = 2'000'000;  ///< per job; more: RESOURCE_EXHAUSTED
  std::int64_t max_queued = 10'000;   ///< queued jobs; more: RESOURCE_EXHAUSTED
  std::int64_t max_jobs_per_user = 1000;  ///< unfinished jobs of one user (a search counts once); more: RESOURCE_EXHAUSTED
  int max_running_per_user = 0;       ///< worker jobs of one user running at once (the rest wait); 0 = no limit
  double max_calls_per_second = 100;  ///< calls per user (bursts of twice that); more: RESOURCE_EXHAUSTED; 0 = no limit
  double max_failed_auth_per_second = 1;  ///< UNAUTHENTICATED calls per client address (bursts of 10); more: RESOURCE_EXHAUSTED; 0 = no limit
  int max_watches_per_user = 256;     ///< open watch streams of one user; more: RESOURCE_EXHAUSTED
  int max_watches = 8192;             ///< open watch streams in all; more: RESOURCE_EXHAUSTED
  double min_free_mb = 64;            ///< free space on the disk of `data` below which submissions are refused, MiB
  double checkpoint_seconds = 60;     ///< wall time between checkpoints of a running job, s
  double drain_seconds = 30;          ///< SIGTERM: longest wait for running jobs to checkpoint, s
  std::string tls_cert, tls_key;      ///< PEM files: TLS on the port (both or neither)
  std::string tls_client_ca;          ///< PEM file: client certificates signed by it are required (mTLS)
  bool insecure = false;              ///< allow plaintext, or no users, on an address other than loopback
  std::string reflection = "auto";    ///< gRPC reflection: "on", "off", "auto" (on unless the store has users)
  /// Where runnable jobs run: "local" (the worker threads) or "slurm" (a batch job each, running
  /// `qdstard work` on a node that shares the data directory; the workers only hand jobs out).
  std::string executor = "local";
  struct Slurm {
    std::string partition, account, qos;  ///< sbatch --partition, --account, --qos ("" = Slurm's default)
    std::string options;                  ///< more sbatch arguments, separated by spaces
    double minutes = 30;                  ///< time limit of a batch job: this, plus...
    double minutes_per_million = 600;     ///< ...this per million particles
    int cpus = 0;                         ///< CPUs (OpenMP threads) of a batch job; 0 = threads_per_job, else 1
    std::string data;                     ///< the data directory as the nodes see it ("" = the server's, absolute)
    std::string qdstard;                  ///< qdstard as the nodes see it ("" = this server's binary)
    int max_submissions = 5;              ///< batch jobs per job (each ended early: timeout, node failure...) before it fails
    int max_jobs = 64;                    ///< batch jobs submitted and not ended, at most
  } slurm;
  std::string metrics_listen;         ///< HOST:PORT of the Prometheus endpoint (/metrics); "" = none
};

/// Throws std::runtime_error when DATA/qdstar.sqlite is missing or empty while DATA/jobs/ holds job
/// folders: a new store there would orphan them (F6). Checked before anything creates the store.
void check_store_beside_jobs(const std::filesystem::path& data);

/// A new random id: `prefix` and 16 hex digits ("job-0123456789abcdef").
std::string new_id(const char* prefix);

/// Who makes a call (auth.hpp finds out from its token). A user sees, watches, fetches and cancels
/// their own jobs and sweeps, and their own Q_D* points; an admin every user's. Another user's job is
/// not found, as an id that never existed is (its existence does not leak).
struct Caller {
  std::string user;    ///< the owner name of what this caller submits; "" = the local operator
  bool admin = false;  ///< sees every job
  bool may_see(const std::string& owner) const { return admin || owner == user; }
  /// The owner a list is restricted to: nullopt (every owner) for an admin.
  std::optional<std::string> scope() const { return admin ? std::nullopt : std::optional<std::string>(user); }
};
/// The caller on a server whose store has no users (no tokens asked for: loopback or --insecure),
/// and the server's own calls: owner "", sees every job.
inline const Caller kLocalOperator{"", true};

/// An error for the caller's status (code + message naming the field).
struct ApiError {
  grpc::StatusCode code;
  std::string message;
};

/// Latest progress per job and a change counter that watch streams wait on. A publisher never
/// waits for a reader: readers take the latest state.
class Hub {
 public:
  void publish(const std::string& id, const v1::Progress* progress, const std::string& message = "");
  /// Wait until the global version passes `seen` or the timeout; returns the current version.
  std::uint64_t wait(std::uint64_t seen, std::chrono::milliseconds timeout);
  std::uint64_t version() const;
  /// Version of one job's entry (0 = never published).
  std::uint64_t version(const std::string& id) const;
  std::optional<v1::Progress> progress(const std::string& id) const;
  /// Messages of `id` newer than `cursor` (updated).
  std::vector<std::string> messages(const std::string& id, std::uint64_t& cursor) const;
  void wake_all();
  /// `id` reached a final state (its state and result are in the store from now on). Its entry
  /// stays for late watchers while it is among the last kRetained retired, then it is dropped, so
  /// the hub holds the running jobs and at most kRetained others however many jobs have run.
  void retire(const std::string& id);
  std::size_t size() const;  ///< entries held
  static constexpr std::size_t kRetained = 256;

 private:
  struct Entry {
    std::uint64_t version = 0;
    std::optional<v1::Progress> progress;
    std::vector<std::pair<std::uint64_t, std::string>> messages;  // last 64
  };
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::uint64_t version_ = 0;
  std::map<std::string, Entry> entries_;
  std::deque<std::string> retired_;  ///< retired ids, oldest first
};

class JobManager {
 public:
  /// Opens (migrates) the store, requeues jobs a previous process left RUNNING, and reschedules
  /// searches. Throws std::runtime_error naming the problem.
  explicit JobManager(ServeConfig config);
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  void start();
  /// Stop accepting work; running jobs checkpoint and go back to QUEUED; joins the workers (at most
  /// drain_seconds, then they are abandoned to the next start's requeue).
  void drain();
  bool draining() const { return draining_; }

  // The calls of the API, each on behalf of `who`: what it submits is theirs; a job or sweep that is
  // not theirs (Caller::may_see) is NOT_FOUND, with the message of an unknown id.
  v1::SubmitJobResponse submit_job(const Caller& who, const v1::SubmitJobRequest& req);
  v1::SubmitSweepResponse submit_sweep(const Caller& who, const v1::SubmitSweepRequest& req);
  v1::Job get_job(const Caller& who, const std::string& id, bool events = true);
  v1::ListJobsResponse list_jobs(const Caller& who, const v1::ListJobsRequest& req);
  v1::Job cancel_job(const Caller& who, const std::string& id);
  v1::Sweep get_sweep(const Caller& who, const std::string& id);
  v1::ListSweepsResponse list_sweeps(const Caller& who, const v1::ListSweepsRequest& req);
  v1::Sweep cancel_sweep(const Caller& who, const std::string& id);
  /// The caller's stored Q_D* points (an admin's: everyone's) of a material, speed and angle.
  v1::QdstarCurve curve(const Caller& who, const v1::QueryCurveRequest& req);
  /// A snapshot file to serve: its path and what was recorded when it was written.
  struct SnapshotFile {
    std::filesystem::path path;
    std::int64_t size = -1;  ///< bytes as written; -1: not recorded (written before the record)
    std::string sha256;      ///< hex, as written; "" where not recorded
  };
  /// The snapshot file of a job (validated name), for FetchSnapshot: a regular file (not a link or a
  /// folder) inside the data directory, of its recorded size. ApiError NOT_FOUND (no such snapshot)
  /// or DATA_LOSS (the file is missing, not such a file, or truncated) otherwise.
  SnapshotFile snapshot_file(const Caller& who, const std::string& job_id, const std::string& name);

  Hub& hub() { return hub_; }
  Metrics& metrics() { return metrics_; }
  storage::Store& store() { return *store_; }
  const ServeConfig& config() const { return cfg_; }

 private:
  void worker_loop(int index);
  /// A claimed job that must not run: cancelled while it ran before a restart, or past the limit of
  /// attempts without a checkpoint. Finishes it and returns true.
  bool ended_before_start(const storage::JobRecord& job);
  /// The sink of a job's reports (a search's trial: with the search's finished trials).
  StoreSink sink_for(const storage::JobRecord& job);
  int threads_per_job() const;
  /// Runs a claimed job on this worker thread.
  void run_job(const storage::JobRecord& job);
  /// Slurm (slurm.cpp): hand a claimed job to Slurm as a batch job; the thread that follows the
  /// batch jobs (their journals, end.json and Slurm's state) and ends, requeues or fails their jobs;
  /// one pass of it over one job; scancel a job's batch job if it has one.
  void dispatch_slurm(const storage::JobRecord& job);
  void slurm_loop();
  void slurm_check(const std::string& id);
  void slurm_cancel(const std::string& id);
  void slurm_track(const storage::JobRecord& job);
  std::size_t slurm_in_flight();
  /// Records how an attempt ended (any executor): the job's final state, its progress and summary,
  /// the metrics, the watchers, and the next step of its search or sweep.
  void finish_attempt(const storage::JobRecord& job, const AttemptOutcome& out, bool cancelled);
  /// Run `write` (the store writes that end job `id`) until it succeeds. While the store cannot be
  /// written (a full disk) the job is parked: it stays RUNNING, watchers and the log say why, and the
  /// write is tried again every 5 s. False when the server stops first (the next start requeues the
  /// job, which resumes from its checkpoint) or the write is refused for good (the job is final).
  bool until_stored(const std::string& id, const std::function<void()>& write);
  /// Next step of a search job: enqueue its next trial, or finish it with Q_D*. On a full disk (the
  /// store cannot be written, or a trial failed for want of space) the search is parked instead:
  /// it stays as it is, watchers and the log say why, and retry_parked_searches takes it up again.
  void advance_search(const std::string& id);
  /// advance_search for each parked search, at most every 5 s (called from the worker loop).
  void retry_parked_searches();
  /// Parks search `id` (under search_mu_): logged and published at most once a minute.
  void park_search(const std::string& id, const std::string& why);
  /// The stored Q_D* nearest in resolution to the search's target among its owner's searches
  /// (scheduler.cpp), for its first trial.
  std::optional<storage::QdstarPoint> stored_guess(const scene::QdstarSearch& s, const storage::JobRecord& search);
  storage::JobRecord new_record(const v1::Scene& scene, const std::string& key, int priority,
                                const google::protobuf::Map<std::string, std::string>& labels);
  void check_scene(const v1::Scene& scene, const std::string& field) const;
  /// RESOURCE_EXHAUSTED naming the disk when the data directory's has less than min_free_mb free.
  void check_disk() const;
  std::filesystem::path job_dir(const std::string& id) const { return cfg_.data / "jobs" / id; }
  void notify_workers();

  ServeConfig cfg_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<sim::BodyCache> bodies_;
  Hub hub_;
  Metrics metrics_;
  std::atomic<bool> draining_{false}, stopping_{false};
  std::vector<std::thread> workers_;
  std::mutex work_mu_;
  std::condition_variable work_cv_;
  std::mutex search_mu_;
  /// Parked searches (under search_mu_): id -> when the reason was last logged.
  std::map<std::string, std::chrono::steady_clock::time_point> parked_;
  std::chrono::steady_clock::time_point parked_retry_{};  ///< the next retry (under search_mu_)
  std::mutex cancel_mu_;
  std::set<std::string> cancel_;  // running jobs asked to stop
  std::string body_error_;        // the body cache's last error already logged (under cancel_mu_)
  std::atomic<int> running_{0};
  /// The batch jobs followed (Slurm executor), by job id, under slurm_mu_.
  struct SlurmTracked {
    storage::JobRecord job;
    std::unique_ptr<StoreSink> sink;
    std::unique_ptr<JournalReader> reader;
    std::chrono::steady_clock::time_point next_state_check{};
    int ended_checks = 0;  ///< passes that found the batch job ended without end.json
  };
  std::mutex slurm_mu_;
  std::map<std::string, SlurmTracked> slurm_jobs_;
  FolderWatch watch_;  ///< the followed batch jobs' folders
  std::thread slurm_thread_;
};

}  // namespace qdstar::server
