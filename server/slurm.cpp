// qdstar server: the Slurm executor (see slurm.hpp, jobs.hpp and docs/architecture.md). A claimed job
// becomes one batch job running `qdstard work` on a node; the server follows its journal (progress,
// snapshots, checkpoints), its end.json and Slurm's state, and ends, requeues or fails the job.
#include "slurm.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <cstring>

#include "files/atomic_file.hpp"
#include "jobs.hpp"
#include "work.hpp"

extern char** environ;

namespace qdstar::server {

int run_command(const std::vector<std::string>& argv, std::string& output) {
  output.clear();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return 127;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    output = argv[0] + ": cannot be run (" + std::strerror(rc) + ")";
    return 127;
  }
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (output.size() < (64u << 10)) output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

namespace {

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

/// The value of KEY=VALUE in scontrol's one-line output ("" if absent).
std::string field(const std::string& line, const std::string& key) {
  const std::string k = " " + key + "=";
  const std::string padded = " " + line;
  const auto at = padded.find(k);
  if (at == std::string::npos) return "";
  const auto from = at + k.size();
  return padded.substr(from, padded.find_first_of(" \n", from) - from);
}

/// A shell word in single quotes.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// The last lines of a text file (at most `bytes` of its end), for a reason.
std::string tail_of(const std::filesystem::path& path, std::size_t bytes = 600) {
  std::string t = trimmed(files::read_file(path).value_or(""));
  if (t.size() > bytes) t = "..." + t.substr(t.size() - bytes);
  std::replace(t.begin(), t.end(), '\n', ' ');
  return t;
}

}  // namespace

bool slurm_active(const std::string& state) {
  for (const char* s : {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
                        "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED"})
    if (state == s) return true;
  return false;
}

std::string SlurmClient::submit(const std::vector<std::string>& args, const std::filesystem::path& script) {
  std::vector<std::string> argv{"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back(script.string());
  std::string out;
  const int rc = run_command(argv, out);
  out = trimmed(out);
  // --parsable prints "ID" or "ID;CLUSTER" (and warnings on lines before it).
  const std::string last = out.substr(out.find_last_of('\n') == std::string::npos ? 0 : out.find_last_of('\n') + 1);
  const std::string id = last.substr(0, last.find(';'));
  if (rc != 0 || id.empty() || id.find_first_not_of("0123456789_") != std::string::npos)
    throw std::runtime_error("sbatch failed (exit " + std::to_string(rc) + "): " + out.substr(0, 400));
  return id;
}

SlurmJobState SlurmClient::state(const std::string& id) {
  std::string out;
  SlurmJobState s;
  if (run_command({"scontrol", "show", "job", "-o", id}, out) != 0) return s;  // unknown, or Slurm unreachable
  s.state = field(out, "JobState");
  s.known = !s.state.empty();
  s.reason = field(out, "Reason");
  s.exit_code = field(out, "ExitCode");
  return s;
}

bool SlurmClient::cancel(const std::string& id) {
  std::string out;
  return run_command({"scancel", id}, out) == 0;
}

// ---- the executor ---------------------------------------------------------------------------------

namespace {

std::filesystem::path self_exe() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path("qdstard") : p;
}

// How much of a batch job's journal the server has applied: journal.applied in its folder, bytes,
// so that a restarted server follows the journal from there and does not store its events and
// snapshots twice. Written after each pass that applied records (a crash between the two repeats at
// most that pass's records); 0 where missing, unreadable or past the journal's end.
std::int64_t applied_offset(const std::filesystem::path& dir) {
  const auto text = files::read_file(dir / "journal.applied");
  if (!text) return 0;
  char* end = nullptr;
  const long long n = std::strtoll(text->c_str(), &end, 10);
  std::error_code ec;
  const auto size = std::filesystem::file_size(dir / "journal.jsonl", ec);
  if (end == text->c_str() || n < 0 || ec || static_cast<std::uintmax_t>(n) > size) return 0;
  return n;
}

void apply_journal(JournalReader& reader, JobSink& sink, const std::filesystem::path& dir) {
  if (reader.apply_new(sink) == 0) return;
  try {
    files::write_file_atomic(dir / "journal.applied", std::to_string(reader.offset()));
  } catch (const std::exception& e) {
    // a full disk: a restart would apply these records again, nothing is lost
    std::fprintf(stderr, "qdstard: %s\n", e.what());
  }
}

}  // namespace

std::size_t JobManager::slurm_in_flight() {
  std::lock_guard<std::mutex> lk(slurm_mu_);
  return slurm_jobs_.size();
}

void JobManager::slurm_track(const storage::JobRecord& job) {
  SlurmTracked t;
  t.job = job;
  t.sink = std::make_unique<StoreSink>(sink_for(job));
  t.reader = std::make_unique<JournalReader>(job_dir(job.id), applied_offset(job_dir(job.id)));
  (void)watch_.add(job.id, job_dir(job.id));  // else it is read at each pass
  std::lock_guard<std::mutex> lk(slurm_mu_);
  slurm_jobs_[job.id] = std::move(t);
}

void JobManager::dispatch_slurm(const storage::JobRecord& job) {
  if (ended_before_start(job)) return;
  auto fail = [&](const std::string& why) {
    AttemptOutcome out;
    out.state = storage::kFailed;
    out.error = why;
    finish_attempt(job, out, false);
  };
  const auto& sc = cfg_.slurm;
  if (job.slurm_submissions >= sc.max_submissions)
    return fail("submitted to Slurm " + std::to_string(job.slurm_submissions) +
                " times, and each batch job ended before the job did (qdstard serve --slurm-max-submissions)");
  const auto dir = job_dir(job.id);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  // The files of an earlier batch job, applied already: this one starts them afresh; so do the
  // temporaries a killed one left (no batch job of this job runs now).
  for (const char* f : {"end.json", "journal.jsonl", "journal.applied", "progress.json"}) std::filesystem::remove(dir / f, ec);
  (void)files::remove_orphan_temporaries(dir, true);
  const std::filesystem::path node_data = sc.data.empty() ? std::filesystem::absolute(cfg_.data) : std::filesystem::path(sc.data);
  const std::string exe = sc.qdstard.empty() ? self_exe().string() : sc.qdstard;
  const int cpus = sc.cpus > 0 ? sc.cpus : std::max(1, cfg_.threads_per_job);
  try {
    write_work_file(dir, AttemptInput{job.id, job.scene_json, job.checkpoint, node_data, cpus, cfg_.checkpoint_seconds});
    files::write_file_atomic(dir / "job.sh", "#!/bin/sh\n# qdstard's batch job for " + job.id + "\nexec " + quoted(exe) +
                                                 " work --data " + quoted(node_data.string()) + " --job " + job.id + "\n");
  } catch (const std::exception& e) {
    return fail(std::string("cannot write the batch job's files: ") + e.what());
  }
  const double minutes = sc.minutes + sc.minutes_per_million * static_cast<double>(job.particles) / 1e6;
  std::vector<std::string> args{"--job-name=qdstar-" + job.id, "--output=" + (node_data / "jobs" / job.id / "slurm-%j.out").string(),
                                "--chdir=" + (node_data / "jobs" / job.id).string(), "--cpus-per-task=" + std::to_string(cpus),
                                "--ntasks=1", "--no-requeue", "--time=" + std::to_string(static_cast<long>(std::ceil(minutes)))};
  if (!sc.partition.empty()) args.push_back("--partition=" + sc.partition);
  if (!sc.account.empty()) args.push_back("--account=" + sc.account);
  if (!sc.qos.empty()) args.push_back("--qos=" + sc.qos);
  std::istringstream extra(sc.options);
  for (std::string w; extra >> w;) args.push_back(w);
  std::string slurm_id;
  try {
    slurm_id = SlurmClient().submit(args, dir / "job.sh");
  } catch (const std::exception& e) {
    return fail(std::string("Slurm did not take the job: ") + e.what());
  }
  storage::JobRecord rec = job;
  rec.slurm_job_id = slurm_id;
  (void)until_stored(job.id, [&] { store_->set_slurm_submission(job.id, slurm_id); });
  rec.slurm_submissions = job.slurm_submissions + 1;
  slurm_track(rec);
  hub_.publish(job.id, nullptr, "submitted to Slurm as batch job " + slurm_id);
}

void JobManager::slurm_cancel(const std::string& id) {
  std::string slurm_id;
  {
    std::lock_guard<std::mutex> lk(slurm_mu_);
    const auto it = slurm_jobs_.find(id);
    if (it == slurm_jobs_.end()) return;
    slurm_id = it->second.job.slurm_job_id;
  }
  // The worker gets SIGTERM, checkpoints and writes end.json; slurm_check then finds the cancel.
  if (!SlurmClient().cancel(slurm_id)) std::fprintf(stderr, "qdstard: scancel %s (job %s) failed\n", slurm_id.c_str(), id.c_str());
}

void JobManager::slurm_loop() {
  // A job's files are read when its folder changes (inotify), and all of them at every pass: every
  // 1 s where inotify sees the workers' writes (a local file system), every 0.2 s where it may not (a
  // network one: they write from other nodes) or is not available. A pass also asks Slurm for each
  // job's state, at most every 5 s a job (slurm_check).
  const std::string network = network_fs_name(cfg_.data);
  const auto pass_every = std::chrono::milliseconds(network.empty() && watch_.ok() ? 1000 : 200);
  std::fprintf(stderr, "qdstard: following batch jobs' folders %s, and all of them every %.1f s\n",
               !watch_.ok() ? "by reading them (inotify is not available)"
               : network.empty() ? "as they change (inotify)"
                                 : ("as this machine sees them change, on " + network).c_str(),
               static_cast<double>(pass_every.count()) / 1000.0);
  auto next_pass = std::chrono::steady_clock::now();
  FolderWatch::Changes changed;
  while (!stopping_) {
    const auto now = std::chrono::steady_clock::now();
    const bool pass = now >= next_pass || changed.all;
    if (pass) next_pass = now + pass_every;
    std::vector<std::string> ids;
    {
      std::lock_guard<std::mutex> lk(slurm_mu_);
      if (pass) {
        for (const auto& [id, t] : slurm_jobs_) ids.push_back(id);
      } else {
        for (const auto& id : changed.ids)
          if (slurm_jobs_.count(id)) ids.push_back(id);
      }
    }
    for (const auto& id : ids) {
      try {
        slurm_check(id);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "qdstard: following job %s on Slurm: %s\n", id.c_str(), e.what());
      }
    }
    // At most 0.2 s, so that a stop is seen soon.
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next_pass - std::chrono::steady_clock::now());
    changed = watch_.wait(std::clamp(left, std::chrono::milliseconds(0), std::chrono::milliseconds(200)));
  }
}

void JobManager::slurm_check(const std::string& id) {
  storage::JobRecord job;
  StoreSink* sink = nullptr;
  JournalReader* reader = nullptr;
  {
    std::lock_guard<std::mutex> lk(slurm_mu_);
    auto& t = slurm_jobs_.at(id);
    job = t.job;
    sink = t.sink.get();
    reader = t.reader.get();
  }
  auto untrack = [&] {
    watch_.remove(id);
    std::lock_guard<std::mutex> lk(slurm_mu_);
    slurm_jobs_.erase(id);
    notify_workers();  // room for another batch job
  };
  auto cancel_requested = [&] {
    const auto now = store_->get_job(id);
    std::lock_guard<std::mutex> lc(cancel_mu_);
    return cancel_.count(id) > 0 || (now && now->cancel_requested);
  };
  auto requeue = [&](const std::string& why) {
    (void)until_stored(id, [&] { store_->requeue(id, why + "; requeued, it resumes from its last checkpoint"); });
    hub_.publish(id, nullptr, "requeued (" + why + ")");
    untrack();
  };
  const auto dir = job_dir(id);
  apply_journal(*reader, *sink, dir);  // what it wrote since the last pass (a refused record: at the next)
  if (const auto end = read_end_file(dir)) {
    apply_journal(*reader, *sink, dir);
    const bool cancel = cancel_requested();
    if (end->stopped && !cancel) return requeue("Slurm stopped batch job " + job.slurm_job_id + " before its end");
    finish_attempt(job, *end, cancel);
    return untrack();
  }
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lk(slurm_mu_);
    auto& t = slurm_jobs_.at(id);
    if (now < t.next_state_check) return;
    t.next_state_check = now + std::chrono::seconds(5);
  }
  const SlurmJobState s = SlurmClient().state(job.slurm_job_id);
  if (s.known && slurm_active(s.state)) return;
  // The batch job ended without end.json (or Slurm no longer knows it). Once more, in case the file
  // is on its way (a network file system), then act.
  {
    std::lock_guard<std::mutex> lk(slurm_mu_);
    if (++slurm_jobs_.at(id).ended_checks < 2) return;
  }
  const std::string what = "Slurm batch job " + job.slurm_job_id + " " + (s.known ? s.state : std::string("is gone")) +
                           (s.reason.empty() || s.reason == "None" ? "" : " (" + s.reason + ")") +
                           (s.exit_code.empty() ? "" : ", exit code " + s.exit_code);
  if (cancel_requested()) {
    AttemptOutcome out;
    out.state = storage::kFailed;
    finish_attempt(job, out, true);
    return untrack();
  }
  if (s.known && (s.state == "FAILED" || s.state == "COMPLETED")) {
    // The batch script ended by itself without the worker's end: it did not start (a bad path, a
    // missing binary) or died on the node. Its output says which.
    AttemptOutcome out;
    out.state = storage::kFailed;
    const std::string log = tail_of(dir / ("slurm-" + job.slurm_job_id + ".out"));
    out.error = "the worker did not start or died on the node: " + what + (log.empty() ? "" : "; its output: " + log);
    finish_attempt(job, out, false);
    return untrack();
  }
  // Killed from outside (a timeout without the grace to write, a node failure, a preemption,
  // scancel with SIGKILL): the job is not at fault.
  requeue(what);
}

}  // namespace qdstar::server
