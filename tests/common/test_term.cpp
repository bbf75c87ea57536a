// common/term and common/cli: durations, the progress bar, the terminal checks, the exit code table.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include "cli/exit_codes.hpp"
#include "term/duration.hpp"
#include "term/terminal.hpp"

namespace qdstar::term {
namespace {

TEST(Duration, SecondsMinutesHours) {
  EXPECT_EQ(format_duration(0), "0s");
  EXPECT_EQ(format_duration(59.4), "59s");
  EXPECT_EQ(format_duration(65), "1m05s");
  EXPECT_EQ(format_duration(3599), "59m59s");
  EXPECT_EQ(format_duration(7260), "2h01m");
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(format_duration(std::numeric_limits<double>::infinity()), "?");
  EXPECT_EQ(format_duration(std::numeric_limits<double>::quiet_NaN()), "?");
}

TEST(Bar, FitsTheTerminal) {
  const std::string tail(200, 'x');
  for (const int columns : {40, 80, 200}) {
    const std::string line = bar_line("job-1", 0.5, tail, columns, false);
    EXPECT_EQ(line.size(), static_cast<std::size_t>(columns - 1)) << columns;
    EXPECT_EQ(line.rfind("job-1 [", 0), 0u);
  }
  EXPECT_EQ(bar_line("", 0.5, "", 20, false), "[=====>    ]");
  EXPECT_EQ(bar_line("", 1.0, " done", 20, false), "[==========] done");
  EXPECT_EQ(bar_line("", 0.0, "", 20, true), "[\033[32m>         \033[0m]");
  EXPECT_EQ(bar_line("", 7.0, "", 20, false), "[==========]");  // clamped
  EXPECT_EQ(bar_line("", std::numeric_limits<double>::quiet_NaN(), "", 20, false), "[>         ]");
}

TEST(Terminal, AFileIsNoTerminalAndNeverColoured) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ::unsetenv("NO_COLOR");
  const Terminal t = terminal_of(f);
  std::fclose(f);
  EXPECT_FALSE(t.tty);
  EXPECT_FALSE(t.color);
  EXPECT_EQ(t.columns, 80);
  EXPECT_EQ(t.rows, 24);
}

TEST(ExitCodes, OneTableForBothPrograms) {
  EXPECT_EQ(cli::kExitOk, 0);
  EXPECT_EQ(cli::kExitIo, 1);
  EXPECT_EQ(cli::kExitUsage, 2);
  EXPECT_EQ(cli::kExitServer, 3);
  EXPECT_EQ(cli::kExitJobFailed, 4);
  EXPECT_EQ(cli::kExitInterrupted, 130);
}

}  // namespace
}  // namespace qdstar::term
