// qdstar server: the observer that connects sim::run to files and the terminal.
#include "runner.hpp"

#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <system_error>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "progress.hpp"
#include "storage/snapshot_writer.hpp"
#include "storage/summary.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace qdstar::server {
namespace {

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop_signal(int) { g_stop = 1; }

/// Snapshots to files, progress to stderr, stop on a signal or when a snapshot cannot be written.
class FileObserver final : public sim::Observer {
 public:
  FileObserver(storage::SnapshotWriter& writer, const std::string& label)
      : writer_(writer), progress_(stderr, label) {}

  void on_progress(const sim::Progress& p) override { progress_.update(p); }

  void on_snapshot(const sim::Snapshot& s) override {
    if (write_error_) return;
    try {
      writer_.write(s);
    } catch (const std::exception& e) {
      write_error_ = std::string("writing snapshot: ") + e.what();
    }
  }

  bool should_stop() override { return write_error_.has_value() || stop_requested(); }

  void finish() { progress_.finish(); }
  const std::optional<std::string>& write_error() const { return write_error_; }

 private:
  storage::SnapshotWriter& writer_;
  ProgressDisplay progress_;
  std::optional<std::string> write_error_;
};

nlohmann::json scene_json_value(const std::string& text) {
  if (text.empty()) return nullptr;
  auto j = nlohmann::json::parse(text, nullptr, false);
  return j.is_discarded() ? nlohmann::json(text) : j;
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C terminates at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop != 0; }

RunOutcome run_scene(const scene::Scene& scene, const RunOptions& options) {
  RunOutcome out;
  sim::Result& r = out.result;
  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec) {
    r.error = "cannot create output directory " + options.out_dir.string() + ": " + ec.message();
    std::fprintf(stderr, "qdstard: %s\n", r.error.c_str());
    return out;
  }

  storage::SnapshotWriter writer(options.out_dir, {"qdstar", QDSTAR_VERSION, options.scene_json});
  FileObserver observer(writer, options.label);
  out.exit_code = kExitOk;
  try {
    r = sim::run(scene, observer);
  } catch (const InvalidInput& e) {
    r = {};
    r.error = std::string("invalid scene: ") + e.what();
    out.exit_code = kExitUsage;
  } catch (const std::exception& e) {
    r = {};
    r.error = std::string("internal error: ") + e.what();
    out.exit_code = kExitIo;
  }
  observer.finish();

  if (observer.write_error()) {
    r.ok = false;
    r.error = *observer.write_error();
    out.exit_code = kExitIo;
  } else if (stop_requested()) {
    r.ok = false;
    r.error = "interrupted";
    out.exit_code = kExitInterrupted;
  } else if (out.exit_code == kExitOk && !r.ok) {
    if (r.error.empty()) r.error = "run failed (no reason given)";
    out.exit_code = kExitJobFailed;
  }
  if (!writer.files().empty()) out.final_snapshot = writer.files().back();

  const auto summary_path = options.out_dir / "summary.json";
  try {
    storage::write_summary(summary_path, storage::make_summary(r, out.final_snapshot.string(),
                                                               scene_json_value(options.scene_json), QDSTAR_VERSION));
    out.summary = summary_path;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: cannot write %s: %s\n", summary_path.c_str(), e.what());
    if (out.exit_code == kExitOk) out.exit_code = kExitIo;
  }
  if (!r.ok) std::fprintf(stderr, "qdstard: %s: %s\n", options.label.c_str(), r.error.c_str());
  return out;
}

}  // namespace qdstar::server
