// qdstar server: progress display (the bar, durations and terminal checks: common/term).
#include "progress.hpp"

#include <algorithm>

#include "term/duration.hpp"
#include "term/terminal.hpp"

namespace qdstar::server {
namespace {

using term::format_duration;

double fraction(const sim::Progress& p) {
  if (!(p.t_end > 0)) return 0;
  return std::clamp(p.t / p.t_end, 0.0, 1.0);
}

std::string printf_string(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

}  // namespace

ProgressDisplay::ProgressDisplay(std::FILE* out, std::string label, Mode mode)
    : out_(out), label_(std::move(label)), start_(Clock::now()) {
  const term::Terminal t = term::terminal_of(out_);
  bar_ = mode == Mode::kBar || (mode == Mode::kAuto && t.tty);
  color_ = bar_ && t.color;
}

ProgressDisplay::~ProgressDisplay() { finish(); }

std::string ProgressDisplay::plain_line(const std::string& label, const sim::Progress& p, double eta_seconds) {
  std::string line = label.empty() ? "" : label + ": ";
  line += printf_string("%5.1f%%", 100.0 * fraction(p));
  line += printf_string(" t=%.4g", p.t) + printf_string("/%.4g", p.t_end);
  line += " step " + std::to_string(p.step);
  line += printf_string(" dt=%.3e", p.dt);
  line += printf_string(" energy_error=%.2e", p.energy_relative_error);
  if (p.particle_updates >= 0 && p.global_updates > 0)
    line += printf_string(" updates=%.2f", static_cast<double>(p.particle_updates) / static_cast<double>(p.global_updates));
  line += " eta " + format_duration(eta_seconds);
  return line;
}

double ProgressDisplay::eta(const sim::Progress& p) const {
  const double f = fraction(p);
  if (f >= 1) return 0;
  if (f <= 0) return -1;
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  return elapsed * (1 - f) / f;
}

void ProgressDisplay::update(const sim::Progress& p) {
  if (finished_) return;
  last_ = p;
  have_ = true;
  pending_ = true;
  const auto now = Clock::now();
  const bool first = last_shown_ == Clock::time_point{};
  const auto interval = bar_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(1000);
  if (!first && now - last_shown_ < interval) return;
  last_shown_ = now;
  pending_ = false;
  if (bar_) {
    draw_bar(p);
  } else {
    std::fprintf(out_, "%s\n", plain_line(label_, p, eta(p)).c_str());
    std::fflush(out_);
  }
}

void ProgressDisplay::draw_bar(const sim::Progress& p) {
  const std::string tail = printf_string(" %5.1f%%", 100.0 * fraction(p)) + " step " + std::to_string(p.step) +
                           printf_string(" dt=%.2e", p.dt) + printf_string(" dE=%.1e", p.energy_relative_error) +
                           " ETA " + format_duration(eta(p));
  // One line redrawn in place (\r), never wrapped: the bar line is cut to the terminal's width.
  const std::string line = term::bar_line(label_, fraction(p), tail, term::terminal_of(out_).columns, color_);
  std::fprintf(out_, "\r%s\033[K", line.c_str());
  std::fflush(out_);
}

void ProgressDisplay::finish() {
  if (finished_) return;
  finished_ = true;
  if (!have_) return;
  if (bar_) {
    if (pending_) draw_bar(last_);
    std::fputc('\n', out_);
  } else if (pending_) {
    std::fprintf(out_, "%s\n", plain_line(label_, last_, eta(last_)).c_str());
  }
  std::fflush(out_);
}

}  // namespace qdstar::server
