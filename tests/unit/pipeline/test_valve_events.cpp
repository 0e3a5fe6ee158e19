// Valve events from synthetic c(t): opening from leaving 0 to reaching 1, closing from
// leaving 1 to reaching 0, with the pressure jump at the start; JSON as summary.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "pipeline/errors.hpp"
#include "pipeline/valve_events.hpp"

using namespace pulmo;

namespace {

// A smooth cycle sampled every dt: closed until t_open, a cosine ramp of `rise` s to 1,
// open until t_close, a ramp of `fall` s back to 0, closed after. Plus noise of size
// `noise` at the bounds (below the tolerance).
struct Series {
  std::vector<double> t, c, jump;
};
Series cycle(double dt, double t_end, double t_open, double rise, double t_close, double fall,
             double noise = 0) {
  Series s;
  const int n = static_cast<int>(std::lround(t_end / dt));
  for (int i = 0; i <= n; ++i) {
    const double t = i * dt;
    double c;
    if (t <= t_open) c = 0;
    else if (t < t_open + rise) c = 0.5 * (1 - std::cos(3.14159265358979 * (t - t_open) / rise));
    else if (t <= t_close) c = 1;
    else if (t < t_close + fall) c = 0.5 * (1 + std::cos(3.14159265358979 * (t - t_close) / fall));
    else c = 0;
    if (c == 0) c = noise * (i % 2);
    if (c == 1) c = 1 - noise * (i % 2);
    s.t.push_back(t);
    s.c.push_back(c);
    s.jump.push_back(1000 * std::sin(2 * 3.14159265358979 * t / 0.8));  // Pa
  }
  return s;
}

}  // namespace

TEST(ValveEvents, OneOpeningOneClosing) {
  const double dt = 1e-4;
  const Series s = cycle(dt, 0.6, 0.02, 0.076, 0.3, 0.042, 1e-8);
  const auto events = detect_valve_events(s.t, s.c, s.jump, 1e-6);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, ValveEvent::Kind::opening);
  EXPECT_NEAR(events[0].start, 0.02, dt / 2);
  ASSERT_TRUE(events[0].end.has_value());
  EXPECT_NEAR(*events[0].end, 0.02 + 0.076, 1.5 * dt);  // first sample within 1e-6 of 1
  EXPECT_NEAR(events[0].duration(), 0.076, 1.5 * dt);
  ASSERT_TRUE(events[0].jump_at_start.has_value());
  EXPECT_NEAR(*events[0].jump_at_start, 1000 * std::sin(2 * 3.14159265358979 * 0.02 / 0.8), 1e-9);
  EXPECT_EQ(events[1].kind, ValveEvent::Kind::closing);
  EXPECT_NEAR(events[1].start, 0.3, dt / 2);
  EXPECT_NEAR(events[1].duration(), 0.042, 1.5 * dt);
  EXPECT_TRUE(events[1].complete());
}

TEST(ValveEvents, ToleranceDecidesWhatCountsAsABound) {
  const Series s = cycle(1e-4, 0.6, 0.02, 0.076, 0.3, 0.042, 1e-4);
  // Noise of 1e-4 at the bounds: with a tolerance of 1e-6 every noisy sample is a motion.
  EXPECT_GT(detect_valve_events(s.t, s.c, {}, 1e-6).size(), 10u);
  const auto events = detect_valve_events(s.t, s.c, {}, 1e-3);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_FALSE(events[0].jump_at_start.has_value());
}

TEST(ValveEvents, IncompleteMotions) {
  // Leaves 0 at 0.1, turns back at 0.4, is at 0 again at 0.4; then opens, and the series ends at c = 0.7.
  std::vector<double> t, c;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(i * 0.01);
    const double x = i * 0.01;
    c.push_back(x < 0.1 ? 0 : x < 0.4 ? std::min(0.6, 2 * (x - 0.1)) * (x < 0.3 ? 1 : (0.4 - x) / 0.1)
                : x < 0.6 ? 0 : std::min(0.7, x - 0.6));
  }
  const auto events = detect_valve_events(t, c);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, ValveEvent::Kind::opening);
  EXPECT_FALSE(events[0].complete());
  EXPECT_NEAR(events[0].start, 0.1, 1e-12);
  EXPECT_EQ(events[1].kind, ValveEvent::Kind::opening);
  EXPECT_NEAR(events[1].start, 0.6, 1e-12);
  EXPECT_FALSE(events[1].complete());
}

TEST(ValveEvents, StartingOpenAndMidway) {
  // Starts open: the first event is a closing.
  auto open = cycle(1e-3, 0.5, -1.0, 0.1, 0.1, 0.05);
  const auto events = detect_valve_events(open.t, open.c);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, ValveEvent::Kind::closing);
  EXPECT_NEAR(events[0].start, 0.1, 1e-9);
  // Starts between the bounds: that first motion has no event.
  std::vector<double> t = {0, 0.1, 0.2, 0.3, 0.4}, c = {0.5, 0.8, 1.0, 1.0, 0.5};
  const auto mid = detect_valve_events(t, c);
  ASSERT_EQ(mid.size(), 1u);
  EXPECT_EQ(mid[0].kind, ValveEvent::Kind::closing);
  EXPECT_NEAR(mid[0].start, 0.3, 1e-12);
  EXPECT_FALSE(mid[0].complete());
}

TEST(ValveEvents, InstantaneousJumpsInOneStep) {
  std::vector<double> t = {0, 1, 2, 3, 4}, c = {0, 0, 1, 1, 0};
  const auto e = detect_valve_events(t, c);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].start, 1);
  EXPECT_EQ(*e[0].end, 2);
  EXPECT_EQ(e[1].start, 3);
  EXPECT_EQ(*e[1].end, 4);
}

TEST(ValveEvents, BadSeries) {
  EXPECT_THROW(detect_valve_events({0, 1}, {0}), pulmo::InputError);
  EXPECT_THROW(detect_valve_events({0, 1}, {0, 1}, {5}), pulmo::InputError);
  EXPECT_THROW(detect_valve_events({0, 0}, {0, 1}), pulmo::InputError);
  EXPECT_THROW(detect_valve_events({0, 1}, {0, std::nan("")}), pulmo::InputError);
  EXPECT_THROW(detect_valve_events({0, 1}, {0, 1}, {}, 0.7), pulmo::InputError);
  try {
    detect_valve_events({0, 2, 1}, {0, 0, 0}, {}, 1e-6, "RUN/monitor.csv");
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("RUN/monitor.csv"), std::string::npos);
  }
  EXPECT_TRUE(detect_valve_events({}, {}).empty());
}

TEST(ValveEvents, Json) {
  std::vector<double> t = {0, 1, 2, 3, 4, 5}, c = {0, 0, 1, 1, 0.5, 0.5}, jump = {10, 20, 30, 40, 50, 60};
  const auto j = valve_events_json(detect_valve_events(t, c, jump));
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["kind"], "opening");
  EXPECT_EQ(j[0]["start"], 1.0);
  EXPECT_EQ(j[0]["end"], 2.0);
  EXPECT_EQ(j[0]["duration"], 1.0);
  EXPECT_EQ(j[0]["complete"], true);
  EXPECT_EQ(j[0]["jump_at_start_Pa"], 20.0);
  EXPECT_EQ(j[1]["kind"], "closing");
  EXPECT_EQ(j[1]["start"], 3.0);
  EXPECT_TRUE(j[1]["end"].is_null());
  EXPECT_TRUE(j[1]["duration"].is_null());
  EXPECT_EQ(j[1]["complete"], false);
  EXPECT_EQ(j[1]["jump_at_start_Pa"], 40.0);
}
