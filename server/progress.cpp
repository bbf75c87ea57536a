// qdstar server: progress display (no progress-bar library is packaged; ANSI codes by hand).
#include "progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace qdstar::server {
namespace {

int terminal_columns(std::FILE* out) {
  winsize ws{};
  if (::ioctl(::fileno(out), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) return ws.ws_col;
  return 80;
}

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
  const bool tty = ::isatty(::fileno(out_)) != 0;
  bar_ = mode == Mode::kBar || (mode == Mode::kAuto && tty);
  const char* no_color = std::getenv("NO_COLOR");
  color_ = bar_ && tty && (no_color == nullptr || no_color[0] == '\0');
}

ProgressDisplay::~ProgressDisplay() { finish(); }

std::string ProgressDisplay::format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto total = static_cast<long long>(std::llround(s));
  char buf[48];
  if (total < 60) {
    std::snprintf(buf, sizeof buf, "%llds", total);
  } else if (total < 3600) {
    std::snprintf(buf, sizeof buf, "%lldm%02llds", total / 60, total % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", total / 3600, (total % 3600) / 60);
  }
  return buf;
}

std::string ProgressDisplay::plain_line(const std::string& label, const sim::Progress& p, double eta_seconds) {
  std::string line = label.empty() ? "" : label + ": ";
  line += printf_string("%5.1f%%", 100.0 * fraction(p));
  line += printf_string(" t=%.4g", p.t) + printf_string("/%.4g", p.t_end);
  line += " step " + std::to_string(p.step);
  line += printf_string(" dt=%.3e", p.dt);
  line += printf_string(" energy_error=%.2e", p.energy_relative_error);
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
  const double f = fraction(p);
  // Text after the bar; the bar takes what is left of the line (never wrap: \r redraws one line).
  std::string tail = printf_string(" %5.1f%%", 100.0 * f) + " step " + std::to_string(p.step) +
                     printf_string(" dt=%.2e", p.dt) + printf_string(" dE=%.1e", p.energy_relative_error) +
                     " ETA " + format_duration(eta(p));
  std::string head = label_.empty() ? "" : label_ + " ";
  // Fixed bar width (room for the longest tail) so that the bar does not jitter as the tail changes.
  constexpr int kTailRoom = 58;
  const int columns = terminal_columns(out_) - 1;
  const int width = std::clamp(columns - static_cast<int>(head.size()) - 2 - kTailRoom, 10, 40);
  const auto room = static_cast<std::size_t>(std::max(0, columns - width - 2 - static_cast<int>(head.size())));
  if (tail.size() > room) tail.resize(room);
  const int filled = static_cast<int>(std::floor(f * width));
  std::string bar(static_cast<std::size_t>(filled), '=');
  if (filled < width) bar += '>';
  bar.resize(static_cast<std::size_t>(width), ' ');
  const char* on = color_ ? "\033[32m" : "";
  const char* off = color_ ? "\033[0m" : "";
  std::fprintf(out_, "\r%s[%s%s%s]%s\033[K", head.c_str(), on, bar.c_str(), off, tail.c_str());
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
