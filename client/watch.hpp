// qdstar client: live progress of a job or a sweep on a terminal (stderr), redrawn in place with ANSI
// codes (no progress-bar library is packaged), coloured unless NO_COLOR is set. The same look as
// `qdstard run` (server/progress.cpp): "[=====>    ]" bars, ETA as "3m05s". Off a terminal the client
// prints JSON lines instead (commands.cpp).
#pragma once
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "qdstar/v1/service.pb.h"

namespace qdstar::client {

struct Terminal {
  bool tty = false;
  bool color = false;  ///< a terminal and NO_COLOR unset or empty
  int columns = 80;
  int rows = 24;
};
Terminal terminal_of(std::FILE* out);

/// "HEAD [=====>    ] TAIL", at most columns - 1 visible characters (the tail is cut, never wrapped).
/// The bar is 10 to 30 characters wide, fixed for a given terminal width (no jitter as the tail
/// changes); green when `color`.
std::string bar_line(const std::string& head, double fraction, const std::string& tail, int columns, bool color);

/// The text after a job's bar: its state unless running, then progress_text().
std::string job_tail(const v1::Job& job);
/// One line of a sweep's search job: "job-... RUNNING  basalt R=1e+04 m v=3000 m/s 45deg  42.0% ...".
std::string sweep_job_line(const v1::Job& job, int columns);
/// The lines of a sweep's display: one per search job (at most max_lines - 1, running ones first,
/// then "... N more"), and the total bar last.
std::vector<std::string> sweep_lines(const v1::SweepUpdate& u, const Terminal& term);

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
