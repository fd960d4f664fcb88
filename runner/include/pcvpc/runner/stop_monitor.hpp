#pragma once
/// @file
/// How a flight stopped, judged on the simulator's true state (DESIGN §11 "Braking before
/// levelling"): from the first failsafe entry after the mission clock started to the touchdown.
///
/// The entry is the first of
/// - a CONTROL in MODE_VELOCITY_HOLD (the controller brakes on its own estimate),
/// - a CONTROL in MODE_FAILSAFE (the controller hands the vehicle to the autopilot),
/// - the autopilot's own failsafe on a CONTROL timeout, seen in SIM_TRUTH as a new entry in its
///   failsafe counter.
/// Everything is read from the flight's messages (SIM_TRUTH, CONTROL, REFERENCE), so a lockstep
/// flight and a real-time flight's log are judged by the same code.
/// A stop ends at the touchdown, or when the mission resumes (a CONTROL in MODE_MPC or
/// MODE_PLAN_HOLD after the entry: the causes cleared before the descent and the controller flies
/// again, or a respawned controller took over from the autopilot); a later failsafe is a stop of
/// its own. From the entry the braking bound is what a vehicle decelerating at `kBrakeDecelM_s2` needs from
/// the true horizontal speed at entry, v²/(2 a), plus 1 m for the reaction time and the settling;
/// the drift is the horizontal distance from the true position at entry to the touchdown point
/// (or to where the mission resumed).
/// The touchdown speeds are those of the last true state before ground contact zeroes them.
///
/// The landing phase is the final descent: it starts at the later of the stack's announced
/// descent (a CONTROL in PHASE_DESCEND, or the autopilot's own: SIM_TRUTH autopilot_descending) and the
/// last true sample before touchdown at which the vehicle was not sinking (v_z ≥ −0.1 m/s). An
/// altitude below 0.3 m before it is a vehicle that hit the ground while it should have held
/// its height.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::runner {

/// The deceleration the braking bound assumes [m/s²].
inline constexpr double kBrakeDecelM_s2 = 3.0;

struct StopRecord {
  // Entry.
  double entry_s = 0.0;          ///< since the scenario start [s]
  std::string entry_by;          ///< "velocity hold" | "controller failsafe" | "autopilot timeout"
  model::Vec3 entry_p_w = model::Vec3::Zero();  ///< true position at entry [m]
  double entry_speed_mps = 0.0;  ///< true horizontal speed at entry [m/s]
  // Touchdown (the first ground contact after entry).
  bool touched_down = false;
  double touchdown_s = 0.0;                         ///< since the scenario start [s]
  model::Vec3 touchdown_p_w = model::Vec3::Zero();  ///< last true position before contact [m]
  double touchdown_horizontal_mps = 0.0;  ///< true horizontal speed before contact [m/s]
  double touchdown_vertical_mps = 0.0;    ///< true downward speed before contact [m/s]
  double touchdown_tilt_deg = 0.0;        ///< true tilt before contact [deg]
  // Over the stop.
  double drift_m = 0.0;  ///< horizontal distance entry → touchdown (else → last sample) [m]
  double max_tilt_after_entry_deg = 0.0;
  double landing_phase_s = 0.0;  ///< start of the landing phase [s since the scenario start]
  /// Lowest true altitude from the mission start to the landing phase [m].
  double min_altitude_before_landing_m = 0.0;
  bool descent_announced = false;  ///< a CONTROL in PHASE_DESCEND or the autopilot's descent
  bool resumed = false;            ///< the mission resumed before a touchdown
  double resume_s = 0.0;           ///< when [s since the scenario start]

  /// v²/(2 · kBrakeDecelM_s2) + 1 m, v the true horizontal speed at entry [m].
  double brakingBoundM() const {
    return entry_speed_mps * entry_speed_mps / (2.0 * kBrakeDecelM_s2) + 1.0;
  }
};

/// Watches a flight's messages (a lockstep runner's observer, or a log read in order).
class StopMonitor {
 public:
  /// `start_utime`: the scenario start [µs]; `ground_z_m`: the body's height when it stands on
  /// the ground (the vehicle's ground clearance) [m].
  StopMonitor(std::int64_t start_utime, double ground_z_m);

  void observe(const std::string& channel, std::int64_t utime, const void* data, int size);

  /// Once the flight is over: every stop, in order (the last may be unfinished: neither landed
  /// nor resumed when the flight ended).
  std::vector<StopRecord> stops() const;
  /// Elapsed time since arming less the mission clock, at the last REFERENCE [s]: how late the
  /// mission runs compared with its nominal schedule (a resynchronised clock hides it from the
  /// tracking error). nullopt before the first REFERENCE.
  std::optional<double> lateness_s() const;

 private:
  struct Sample {
    double t_s = 0.0;
    model::Vec3 p_w = model::Vec3::Zero();
    model::Vec3 v_w = model::Vec3::Zero();
    double tilt_deg = 0.0;
  };
  void enter(double t_s, const std::string& by);
  StopRecord finished(StopRecord r) const;  // with the landing phase filled in

  std::int64_t start_utime_;
  double ground_z_m_;
  std::int64_t sim_entries_seen_ = 0;
  std::optional<double> armed_s_;      // mission clock start, from REFERENCE [s]
  std::optional<double> lateness_s_;
  std::optional<std::string> pending_entry_;  // entered; its true state is the next sample's
  std::optional<StopRecord> rec_;  // the stop in progress (or the last, once landed)
  std::vector<StopRecord> resumed_;
  std::optional<double> announced_descent_s_;
  std::optional<Sample> prev_;
  double last_not_sinking_s_ = 0.0;
  double min_z_since_arming_ = 1e9;   // lowest altitude since arming [m]
  // Lowest altitude since arming, sampled up to each time a not-sinking sample was seen: the
  // minimum before the final descent once it is known where that descent starts.
  double min_z_until_not_sinking_ = 1e9;
  double min_z_until_announced_ = 1e9;
  double min_z_until_entry_ = 1e9;
};

}  // namespace pcvpc::runner
