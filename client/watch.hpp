// qdstar client: live progress of a job or a sweep on a terminal (stderr), redrawn in place with ANSI
// codes, coloured unless NO_COLOR is set. The bar, the terminal checks and the durations are
// common/term's, shared with `qdstard run` (server/progress.cpp). Off a terminal the client prints
// plain event lines, or JSON Lines events with -o json, instead (commands.cpp).
#pragma once
#include <chrono>
#include <array>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "qdstar/v1/service.pb.h"
#include "term/terminal.hpp"

namespace qdstar::client {

using term::bar_line;
using term::Terminal;
using term::terminal_of;

/// "basalt R=10 km v=3000 m/s 45deg" for a search scene (the radius in km, as the curve's plot), the
/// scene's name otherwise.
std::string point_text(const v1::Scene& scene);

/// The text after a job's bar: its state unless running, then progress_text().
std::string job_tail(const v1::Job& job);
/// One line of a sweep's search job: "job-... RUNNING  basalt R=1e+04 m v=3000 m/s 45deg  42.0% ...".
std::string sweep_job_line(const v1::Job& job, int columns);
/// The lines of a sweep's display: one per search job (at most max_lines - 1, running ones first,
/// then "... N more"), and the total bar last.
std::vector<std::string> sweep_lines(const v1::SweepUpdate& u, const Terminal& term);

/// One change in a sweep's stream: a search job whose state or number of finished trials changed
/// (or that is seen for the first time), or the sweep itself (job == nullptr) when its state or its
/// counts changed.
struct SweepChange {
  const v1::Job* job = nullptr;                    ///< points into the update; nullptr: the sweep
  v1::State state_before = v1::STATE_UNSPECIFIED;  ///< STATE_UNSPECIFIED: first seen
  int trials_before = 0;
};

/// The changes of a sweep's stream from one update to the next (the stream repeats the whole sweep
/// whenever any trial's progress moves: a log wants only what changed).
class SweepChanges {
 public:
  /// The search jobs that changed, in the sweep's order, then the sweep if it changed. The first
  /// update: every job and the sweep.
  std::vector<SweepChange> diff(const v1::SweepUpdate& u);

 private:
  std::map<std::string, std::pair<v1::State, int>> jobs_;  ///< id -> state, trials done
  bool seen_ = false;
  v1::State state_ = v1::STATE_UNSPECIFIED;
  std::array<int, 3> counts_{};  ///< completed, failed, cancelled
};

/// Short plain lines for a log, one per event: "job-... basalt R=10 km v=3000 m/s 45deg: trial 3
/// finished", "...: trial 4 started", "...: COMPLETED Q_D*=1.2e+04 J/kg", "sweep-...: 1/2 points done".
std::vector<std::string> sweep_change_lines(const v1::SweepUpdate& u, const std::vector<SweepChange>& changes);

/// Lines redrawn in place: the cursor stays at the end of the last line between draws.
class LiveBlock {
 public:
  explicit LiveBlock(std::FILE* out) : out_(out) {}
  ~LiveBlock() { end(); }
  LiveBlock(const LiveBlock&) = delete;
  LiveBlock& operator=(const LiveBlock&) = delete;

  /// Redraw with `lines`; at most every 100 ms unless `force` (the latest lines are kept either way).
  void draw(std::vector<std::string> lines, bool force = false);
  /// Print a line above the block (an event message), then redraw the block.
  void print_above(const std::string& line);
  /// Draw what is pending and end the block's last line. Idempotent.
  void end();

 private:
  void redraw();
  std::FILE* out_;
  std::vector<std::string> lines_;
  std::size_t drawn_ = 0;  ///< lines on screen
  bool pending_ = false;
  bool ended_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace qdstar::client
