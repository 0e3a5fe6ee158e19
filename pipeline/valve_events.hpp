// Valve events from a series c(t) (thesis Tables 4.4 and 4.6).
//
// An opening runs from the time c leaves 0 until it reaches 1; a closing from the time c
// leaves 1 until it reaches 0. "At 0" means c <= tolerance, "at 1" means c >= 1 - tolerance.
// The start is the time of the last sample at the bound before c moves away from it (the
// step in which the motion begins), the end the time of the first sample at the other
// bound. A motion that returns to the bound it left without reaching the other one, or
// that is still under way when the series ends, is an incomplete event (end unknown).
// The transvalvular pressure jump (p_up - p_down, Pa) at the start is taken from a series
// given with c, sample by sample.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pulmo {

struct ValveEvent {
  enum class Kind { opening, closing };
  Kind kind = Kind::opening;
  double start = 0;                 // [s]
  std::optional<double> end;        // [s]; none: the other bound was not reached
  std::optional<double> jump_at_start;  // transvalvular pressure jump at start [Pa]
  bool complete() const { return end.has_value(); }
  double duration() const { return end ? *end - start : 0.0; }  // [s], 0 if incomplete
};

// t strictly increasing and finite, c finite, jump empty or of the same length (InputError
// naming `source` otherwise). A series that starts between the bounds has no event for
// that first motion (its start is unknown).
std::vector<ValveEvent> detect_valve_events(const std::vector<double>& t,
                                            const std::vector<double>& c,
                                            const std::vector<double>& jump = {},
                                            double tolerance = 1e-6,
                                            const std::string& source = "c(t)");

// The summary.json `valve_events` list (pipeline/README.md): per event
// {"kind": "opening"|"closing", "start": s, "end": s|null, "duration": s|null,
//  "complete": bool, "jump_at_start_Pa": Pa|null}.
nlohmann::json valve_events_json(const std::vector<ValveEvent>& events);

}  // namespace pulmo
