// qdstar server: the observer of a job on a worker (observer.hpp).
#include "observer.hpp"

#include <algorithm>
#include <cmath>

#include "files/disk.hpp"
#include "records.hpp"
#include "storage/checkpoint_io.hpp"
#include "storage/sha256.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace qdstar::server {
namespace {

/// "" when the disk of `dir` has room for `last` more bytes (the size of the last file of that kind)
/// and a 1 MiB margin; else the reason, naming the folder and what it would take.
std::string space_for(const std::filesystem::path& dir, std::int64_t last, const char* what) {
  const std::int64_t need = last + (std::int64_t{1} << 20);
  const std::int64_t free = files::free_bytes(dir);
  if (free < 0 || free >= need) return "";
  return "no space left on device (" + dir.string() + ": " + std::to_string(free / 1024) + " KiB free; a " + what +
         " of this job takes about " + std::to_string(last / 1024) + " KiB)";
}

}  // namespace

JobObserver::JobObserver(JobSink& sink, ObservedJob job, std::function<bool()> stop, std::size_t first_snapshot)
    : sink_(sink), job_(std::move(job)), dir_(job_.dir), stop_(std::move(stop)),
      writer_(dir_, {"qdstar", QDSTAR_VERSION, job_.scene_json}, first_snapshot) {
  last_cp_ = last_store_ = Clock::now();
}

void JobObserver::on_progress(const sim::Progress& p) {
  v1::Progress& g = progress_;
  g.set_step(p.step);
  g.set_time(p.t);
  g.set_dt(p.dt);
  g.set_t_end(p.t_end);
  // Fraction done: t/t_end, except that body scenes map their phases onto consecutive ranges
  // (settle 0-15%, hydro 15-75%, gravity-only 75-100%, each from where the phase began), so the
  // fraction never goes back.
  const std::string phase = p.phase;
  if (phase != phase_) { phase_ = phase; phase_t0_ = phase == "gravity" ? p.t : 0.0; }
  double f = p.t_end > phase_t0_ && std::isfinite(p.t_end) ? std::clamp((p.t - phase_t0_) / (p.t_end - phase_t0_), 0.0, 1.0) : 0.0;
  if (phase == "settle") f = 0.15 * f;
  else if (phase == "hydro") f = 0.15 + 0.6 * f;
  else if (phase == "gravity") f = 0.75 + 0.25 * f;
  f = std::max(f, g.fraction());
  g.set_fraction(f);
  g.set_wall_seconds(p.wall_seconds);
  g.set_eta_seconds(f > 1e-6 ? p.wall_seconds * (1 - f) / f : -1);
  g.set_energy_relative_error(p.energy_relative_error);
  g.set_phase(p.phase);
  if (p.largest_remnant_mass_fraction >= 0) g.set_largest_remnant_mass_fraction(p.largest_remnant_mass_fraction);
  if (p.particle_updates >= 0) {
    g.set_particle_updates(p.particle_updates);
    g.set_global_updates(p.global_updates);
  }
  // Stalled: dt 1e4 below the median of the first 20 steps (taken once).
  if (early_dt_.size() < 20) {
    early_dt_.push_back(p.dt);
    if (early_dt_.size() == 20) {
      std::nth_element(early_dt_.begin(), early_dt_.begin() + 10, early_dt_.end());
      dt_median_ = early_dt_[10];
    }
  } else {
    g.set_stalled(p.dt > 0 && p.dt < 1e-4 * dt_median_);
  }
  const auto now = Clock::now();
  const bool store_it = now - last_store_ > std::chrono::seconds(5);
  if (store_it || now - last_pub_ > std::chrono::milliseconds(200)) {
    sink_.progress(g, store_it);
    last_pub_ = now;
    if (store_it) last_store_ = now;
  }
}

void JobObserver::on_snapshot(const sim::Snapshot& s) {
  if (error_) return;
  if (std::string full = space_for(dir_, snapshot_bytes_, "snapshot"); !full.empty()) {
    error_ = full + ": snapshot not written";
    return;
  }
  try {
    const auto path = writer_.write(s);
    std::int64_t size = 0;
    const std::string sha = storage::sha256_file_hex(path, size);  // FetchSnapshot serves only this file
    snapshot_bytes_ = size;
    sink_.snapshot(std::filesystem::relative(path, job_.data).string(), size, sha);
  } catch (const std::exception& e) {
    const std::string full = space_for(dir_, snapshot_bytes_, "snapshot");
    error_ = (full.empty() ? "" : full + ": ") + "writing snapshot: " + e.what();
  }
}

bool JobObserver::want_checkpoint() {
  return stop_() || Clock::now() - last_cp_ > std::chrono::duration<double>(job_.checkpoint_seconds);
}

void JobObserver::on_checkpoint(const sim::Checkpoint& cp) {
  last_cp_ = Clock::now();
  if (std::string full = space_for(dir_, checkpoint_bytes_, "checkpoint"); !full.empty()) {
    // The run goes on from the previous checkpoint's protection (if any); the reason is recorded.
    sink_.event("checkpoint not written: " + full);
    return;
  }
  try {
    // The snapshots written so far: a resumed run numbers its next snapshot after them.
    sim::Checkpoint c = cp;
    c.scalars["server.snapshots"] = static_cast<double>(writer_.files().size());
    c.strings["server.job_id"] = job_.id;  // a checkpoint copied into another job's folder is refused
    storage::write_checkpoint_hdf5(dir_ / "checkpoint.h5", c, {"qdstar", QDSTAR_VERSION, job_.scene_json});
    std::error_code ec;
    checkpoint_bytes_ = static_cast<std::int64_t>(std::filesystem::file_size(dir_ / "checkpoint.h5", ec));
    sink_.checkpoint(std::filesystem::relative(dir_ / "checkpoint.h5", job_.data).string());
    checkpoints_++;
  } catch (const std::exception& e) {
    // A failed checkpoint does not stop the run; the previous one (if any) stays valid.
    const std::string full = space_for(dir_, checkpoint_bytes_, "checkpoint");
    sink_.event("checkpoint failed: " + (full.empty() ? "" : full + ": ") + e.what());
  }
}

}  // namespace qdstar::server
