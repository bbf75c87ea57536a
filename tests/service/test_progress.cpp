// Tests for server/progress.cpp: the plain progress lines and the rate limit.
#include "progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace qdstar::server {
namespace {

std::string captured(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f) != nullptr) out += buf;
  return out;
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(Progress, PlainLineNamesEveryQuantity) {
  sim::Progress p;
  p.step = 42;
  p.t = 0.05;
  p.t_end = 0.2;
  p.dt = 1.25e-4;
  p.energy_relative_error = 3e-7;
  const auto line = ProgressDisplay::plain_line("sod", p, 65);
  EXPECT_EQ(line, "sod:  25.0% t=0.05/0.2 step 42 dt=1.250e-04 energy_error=3.00e-07 eta 1m05s");
}

TEST(Progress, LinesAreRateLimitedButTheLastIsShown) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressDisplay d(f, "x", ProgressDisplay::Mode::kLines);
    sim::Progress p;
    p.t_end = 1;
    for (int i = 1; i <= 1000; ++i) {
      p.step = i;
      p.t = i / 1000.0;
      d.update(p);
    }
    d.finish();
  }
  const auto out = captured(f);
  std::fclose(f);
  EXPECT_EQ(lines(out), 2) << out;  // the first, then the last (all within a second)
  EXPECT_NE(out.find("step 1 "), std::string::npos) << out;
  EXPECT_NE(out.find("step 1000 "), std::string::npos) << out;
  EXPECT_EQ(out.find('\033'), std::string::npos);  // no escape codes off a terminal
}

TEST(Progress, BarRedrawsInPlace) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressDisplay d(f, "x", ProgressDisplay::Mode::kBar);
    sim::Progress p;
    p.t_end = 1;
    p.t = 1;
    p.step = 9;
    d.update(p);
  }  // destructor finishes the line
  const auto out = captured(f);
  std::fclose(f);
  EXPECT_EQ(out.front(), '\r');
  EXPECT_EQ(lines(out), 1);
  EXPECT_NE(out.find("100.0%"), std::string::npos) << out;
  EXPECT_EQ(out.find("\033[32m"), std::string::npos);  // colour only on a real terminal
}

}  // namespace
}  // namespace qdstar::server
