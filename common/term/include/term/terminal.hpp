// qdstar term: is a stream a terminal, may it be coloured (NO_COLOR, https://no-color.org), how wide
// is it; and the "[=====>    ]" progress bar drawn on it (ANSI codes by hand: no progress-bar
// library is packaged). Used by `qdstard run` (server/progress.cpp) and the client's watch.
#pragma once
#include <cstdio>
#include <string>

namespace qdstar::term {

struct Terminal {
  bool tty = false;
  bool color = false;  ///< a terminal and NO_COLOR unset or empty
  int columns = 80;
  int rows = 24;
};
/// `out` as it is now (a resized window gives new columns and rows).
Terminal terminal_of(std::FILE* out);

/// "HEAD [=====>    ] TAIL", at most columns - 1 visible characters (the tail is cut, never wrapped).
/// The bar is 10 to 30 characters wide, fixed for a given terminal width (no jitter as the tail
/// changes); green when `color`. A fraction outside [0, 1] is clamped; NaN draws an empty bar.
std::string bar_line(const std::string& head, double fraction, const std::string& tail, int columns, bool color);

}  // namespace qdstar::term
