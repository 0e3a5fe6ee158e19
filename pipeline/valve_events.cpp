#include "pipeline/valve_events.hpp"

#include <cmath>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo {
namespace {

enum class Phase { closed, open, opening, closing, unknown };

void check_series(const std::vector<double>& t, const std::vector<double>& c,
                  const std::vector<double>& jump, double tolerance, const std::string& source) {
  if (t.size() != c.size())
    throw InputError(fmt::format("{}: {} times but {} values of c", source, t.size(), c.size()));
  if (!jump.empty() && jump.size() != t.size())
    throw InputError(fmt::format("{}: {} times but {} pressure jumps", source, t.size(), jump.size()));
  if (!(tolerance >= 0 && tolerance < 0.5))
    throw InputError(fmt::format("{}: valve event tolerance {} is not in [0, 0.5)", source, tolerance));
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(c[i]) || (!jump.empty() && !std::isfinite(jump[i])))
      throw InputError(fmt::format("{}: row {} (t = {}) is not finite", source, i, t[i]));
    if (i > 0 && !(t[i] > t[i - 1]))
      throw InputError(fmt::format("{}: times are not strictly increasing at row {} (t = {})", source,
                                   i, t[i]));
  }
}

}  // namespace

std::vector<ValveEvent> detect_valve_events(const std::vector<double>& t,
                                            const std::vector<double>& c,
                                            const std::vector<double>& jump, double tolerance,
                                            const std::string& source) {
  check_series(t, c, jump, tolerance, source);
  std::vector<ValveEvent> events;
  if (t.empty()) return events;
  auto at_closed = [&](size_t i) { return c[i] <= tolerance; };
  auto at_open = [&](size_t i) { return c[i] >= 1 - tolerance; };
  Phase phase = at_closed(0) ? Phase::closed : (at_open(0) ? Phase::open : Phase::unknown);
  auto begin = [&](ValveEvent::Kind kind, size_t i) {
    ValveEvent e;
    e.kind = kind;
    e.start = t[i - 1];
    if (!jump.empty()) e.jump_at_start = jump[i - 1];
    events.push_back(e);
  };
  for (size_t i = 1; i < t.size(); ++i) {
    // Leaving a bound opens an event; the same sample may already reach the other bound.
    if (phase == Phase::closed && !at_closed(i)) {
      begin(ValveEvent::Kind::opening, i);
      phase = Phase::opening;
    } else if (phase == Phase::open && !at_open(i)) {
      begin(ValveEvent::Kind::closing, i);
      phase = Phase::closing;
    }
    switch (phase) {
      case Phase::opening:
        if (at_open(i)) {
          events.back().end = t[i];
          phase = Phase::open;
        } else if (at_closed(i)) {
          phase = Phase::closed;  // fell back: an incomplete opening
        }
        break;
      case Phase::closing:
        if (at_closed(i)) {
          events.back().end = t[i];
          phase = Phase::closed;
        } else if (at_open(i)) {
          phase = Phase::open;  // swung back: an incomplete closing
        }
        break;
      case Phase::unknown:
        if (at_closed(i)) phase = Phase::closed;
        if (at_open(i)) phase = Phase::open;
        break;
      default:
        break;
    }
  }
  return events;
}

nlohmann::json valve_events_json(const std::vector<ValveEvent>& events) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : events) {
    nlohmann::json j;
    j["kind"] = e.kind == ValveEvent::Kind::opening ? "opening" : "closing";
    j["start"] = e.start;
    j["end"] = e.end ? nlohmann::json(*e.end) : nlohmann::json(nullptr);
    j["duration"] = e.end ? nlohmann::json(*e.end - e.start) : nlohmann::json(nullptr);
    j["complete"] = e.complete();
    j["jump_at_start_Pa"] = e.jump_at_start ? nlohmann::json(*e.jump_at_start) : nlohmann::json(nullptr);
    list.push_back(j);
  }
  return list;
}

}  // namespace pulmo
