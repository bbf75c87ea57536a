// The settling schedule (sim::settle_schedule): five crossing times in all, the last 2.5 under the true
// gravity, and a gravity boost that keeps the boosted central compression P_c k / A below 1%.
#include <gtest/gtest.h>

#include "sim/bodies.hpp"

namespace sm = qdstar::sim;

namespace {
double total_time(const std::vector<sm::SettleStage>& s) {
  double t = 0;
  for (const auto& st : s) t += st.crossing_times;
  return t;
}
}  // namespace

TEST(Settle, ScheduleBoostsGravityWhereTheBodyIsStiff) {
  const double A = 2.67e10;  // basalt, Pa
  // R = 100 km: P_c = 1.02e7 Pa, 0.01 A / P_c = 26 -> the cap 20, stepped down 20, 5, 2, then 1.
  const auto s = sm::settle_schedule(1.02e7, A);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s[0].gravity_factor, 20);
  EXPECT_DOUBLE_EQ(s[1].gravity_factor, 5);
  EXPECT_DOUBLE_EQ(s[2].gravity_factor, 2);
  EXPECT_DOUBLE_EQ(s.back().gravity_factor, 1);
  EXPECT_DOUBLE_EQ(s.back().crossing_times, 2.5);
  EXPECT_DOUBLE_EQ(total_time(s), 5);
  for (std::size_t i = 1; i < s.size(); ++i) EXPECT_LE(s[i].gravity_factor, s[i - 1].gravity_factor);
}

TEST(Settle, ScheduleKeepsTheBoostedCompressionBelowOnePercent) {
  const double A = 2.67e10;
  // R = 300 km: P_c about 9.2e7 Pa -> k = 2.9, central compression k P_c / A = 1%.
  const auto s = sm::settle_schedule(9.2e7, A);
  EXPECT_NEAR(s[0].gravity_factor, 0.01 * A / 9.2e7, 1e-12);
  EXPECT_LE(s[0].gravity_factor * 9.2e7 / A, 0.01 + 1e-15);
  EXPECT_DOUBLE_EQ(s[1].gravity_factor, 1);  // k / 4 < 1
  // R = 1000 km: P_c = 1.07e9 Pa, already 4% compressed: no boost at all.
  for (const auto& st : sm::settle_schedule(1.07e9, A)) EXPECT_DOUBLE_EQ(st.gravity_factor, 1);
  EXPECT_DOUBLE_EQ(total_time(sm::settle_schedule(1.07e9, A)), 5);
}

TEST(Settle, BodyKeyNamesTheSchemeAndInterpolation) {
  qdstar::scene::Solver s;
  const auto key = sm::body_key(s, 1.0, 6.674e-11, true, "basalt", 1e4, 2000, 1e13);
  EXPECT_NE(key.find("|scheme=gsph|"), std::string::npos) << key;
  EXPECT_NE(key.find("|interp=linear|"), std::string::npos) << key;
  EXPECT_NE(key.find("|settle=2"), std::string::npos) << key;
  s.scheme = qdstar::scene::Scheme::kSPH;
  s.interpolation = qdstar::scene::Interpolation::kCubic;
  const auto sph = sm::body_key(s, 1.0, 6.674e-11, true, "basalt", 1e4, 2000, 1e13);
  EXPECT_NE(sph.find("|scheme=sph|"), std::string::npos) << sph;
  EXPECT_NE(sph.find("|interp=cubic|"), std::string::npos) << sph;
  EXPECT_NE(sph, key);
}
