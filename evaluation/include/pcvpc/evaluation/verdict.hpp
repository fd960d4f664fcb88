#pragma once
/// @file
/// The verdict of a flight as one line of text, the same in every tool (pcvpc_lockstep,
/// pcvpc_flight_report and so `./pcvpc fly`, the experiments' per-trial lines):
///
///   quarter_circle: SUCCESS — tracking RMSE 0.15 m, max 0.27 m
///   slalom_3_gates: FAILED — gate 2 missed (gate_2: crossed 0.31 m outside its opening)
///
/// On success the line names what the verdict rests on for the mission kind (docs/evaluation.md);
/// on failure, FlightSummary::reason: every rule broken. Undefined values read "n/a".

#include <optional>
#include <string>

#include "pcvpc/evaluation/evaluator.hpp"

namespace pcvpc::evaluation {

/// "<scenario>: SUCCESS — <what it rests on>" or "<scenario>: FAILED — <reason>".
std::string verdictLine(const FlightSummary& summary);

/// The summary's numbers as indented lines under the verdict (pcvpc_flight_report, pcvpc_lockstep):
/// what the mission kind is judged by first, then what every flight reports.
std::string summaryText(const FlightSummary& summary);

/// `v` with `decimals` digits after the point, or "n/a" when it is undefined (text, Markdown).
std::string text(const std::optional<double>& v, int decimals = 2);

}  // namespace pcvpc::evaluation
