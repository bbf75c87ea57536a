// qdstar server: progress of a run on stderr. On a terminal: one ANSI progress bar redrawn in place
// (fraction t/t_end, step, dt, energy error, ETA), coloured unless NO_COLOR is set (common/term).
// Otherwise (a pipe, a log file, CI): plain lines, at most one a second plus the last one.
#pragma once
#include <chrono>
#include <cstdio>
#include <string>

#include "sim/run.hpp"

namespace qdstar::server {

class ProgressDisplay {
 public:
  enum class Mode { kAuto, kBar, kLines };

  /// `label` prefixes each line (e.g. the scene name). kAuto: a bar when `out` is a terminal.
  ProgressDisplay(std::FILE* out, std::string label, Mode mode = Mode::kAuto);
  ~ProgressDisplay();
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;

  void update(const sim::Progress& p);
  /// Show the last state (if not yet shown) and end the bar's line. Idempotent.
  void finish();

  /// One plain progress line (no newline), e.g. "sod: 42.0% t=0.084/0.2 step 120 dt=1.2e-04 ...".
  static std::string plain_line(const std::string& label, const sim::Progress& p, double eta_seconds);

 private:
  void draw_bar(const sim::Progress& p);
  double eta(const sim::Progress& p) const;

  using Clock = std::chrono::steady_clock;
  std::FILE* out_;
  std::string label_;
  bool bar_ = false;
  bool color_ = false;
  bool have_ = false;      // an update was received
  bool pending_ = false;   // the latest update has not been shown
  bool finished_ = false;
  sim::Progress last_;
  Clock::time_point start_;
  Clock::time_point last_shown_;
};

}  // namespace qdstar::server
