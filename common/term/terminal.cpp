// qdstar term: terminal checks and the progress bar.
#include "term/terminal.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace qdstar::term {

Terminal terminal_of(std::FILE* out) {
  Terminal t;
  t.tty = ::isatty(::fileno(out)) != 0;
  const char* no_color = std::getenv("NO_COLOR");
  t.color = t.tty && (no_color == nullptr || no_color[0] == '\0');
  winsize ws{};
  if (t.tty && ::ioctl(::fileno(out), TIOCGWINSZ, &ws) == 0) {
    if (ws.ws_col > 20) t.columns = ws.ws_col;
    if (ws.ws_row > 4) t.rows = ws.ws_row;
  }
  return t;
}

std::string bar_line(const std::string& head, double fraction, const std::string& tail, int columns, bool color) {
  constexpr int kTailRoom = 70;  // typical tail length: the bar takes what the terminal has beyond it
  const int visible = std::max(columns - 1, 20);
  const int h = static_cast<int>(head.size()) + (head.empty() ? 0 : 1);
  const int width = std::clamp(visible - h - 2 - kTailRoom, 10, 30);
  const double f = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const int filled = static_cast<int>(std::floor(f * width));
  std::string bar(static_cast<std::size_t>(filled), '=');
  if (filled < width) bar += '>';
  bar.resize(static_cast<std::size_t>(width), ' ');
  std::string rest = tail;
  const auto room = static_cast<std::size_t>(std::max(0, visible - h - 2 - width));
  if (rest.size() > room) rest.resize(room);
  const char* on = color ? "\033[32m" : "";
  const char* off = color ? "\033[0m" : "";
  return (head.empty() ? "" : head + " ") + "[" + on + bar + off + "]" + rest;
}

}  // namespace qdstar::term
