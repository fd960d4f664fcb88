#pragma once
/// @file
/// The lower bound a gate course's time is judged against: the minimum time of a point mass that
/// starts at rest and passes through the gate centres in order, with its specific thrust
/// ‖a − g_w‖ ≤ c_max (g_w = (0, 0, −g); no drag, no attitude, no field of view). No vehicle with
/// that thrust flies the course faster, so course_time / bound measures how close to the physical
/// limit a flight gets.
///
/// Direct transcription: each leg (start → gate 1, gate k → gate k + 1) is split into intervals of
/// equal length T_leg / K_leg with a constant acceleration a_n on each, integrated exactly
/// (v⁺ = v + a dt, p⁺ = p + v dt + a dt²/2). The decision variables are every a_n and every T_leg;
/// the constraints are p(end of leg k) = gate k and ‖a_n + g e_z‖² ≤ c_max²; the objective is
/// Σ T_leg, solved by NLopt's SLSQP with exact gradients. Piecewise-constant accelerations are a
/// subset of all acceleration histories, so the transcribed optimum is never below the continuous
/// one; it approaches it from above as the intervals shrink.

#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::experiments {

struct CourseBoundOptions {
  int intervals = 120;       ///< total over all legs (each leg gets ≥ 8, by its straight length)
  double c_max_m_s2 = 16.0;  ///< specific thrust bound [m/s²]
  double gravity_m_s2 = 9.81;
  int max_evaluations = 4000;
};

struct CourseBound {
  bool converged = false;          ///< SLSQP stopped on a tolerance with the constraints met
  std::string message;             ///< NLopt's result, for a report
  int evaluations = 0;             ///< objective evaluations SLSQP used
  double time_s = 0.0;             ///< Σ T_leg [s]
  std::vector<double> leg_time_s;  ///< per leg [s]
  std::vector<int> leg_intervals;  ///< K_leg [-]
  std::vector<double> dt_s;        ///< per interval [s]
  std::vector<model::Vec3> a_w;    ///< per interval [m/s²]
  std::vector<model::Vec3> p_w;    ///< at the interval boundaries (intervals + 1) [m]
  std::vector<model::Vec3> v_w;    ///< at the interval boundaries [m/s]
  double max_gate_error_m = 0.0;   ///< worst |p(end of leg) − gate| [m]
  double max_thrust_excess_m_s2 = 0.0;  ///< worst ‖a − g_w‖ − c_max (≤ 0 when feasible) [m/s²]
};

/// The bound for a point mass at rest at `start_w` through `gates_w` in order (final velocity
/// free). Throws std::invalid_argument for no gates, non-finite points or too few intervals.
CourseBound pointMassCourseTime(const model::Vec3& start_w, const std::vector<model::Vec3>& gates_w,
                                const CourseBoundOptions& options = {});

}  // namespace pcvpc::experiments
