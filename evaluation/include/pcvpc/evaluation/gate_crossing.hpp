#pragma once
/// @file
/// Did the vehicle fly *through* each gate of a course, in order? Judged from the truth track by
/// the evaluator (it may read SIM_TRUTH; the flight nodes may not).
///
/// A gate's landmark frame L sits at the centre of its opening with the AprilTag axes: x_L right
/// and y_L down in the gate plane, z_L along the gate normal *into* the gate, i.e. away from a
/// viewer who sees the tag. A passage is the track crossing the plane z_L = 0 from z_L < 0 to
/// z_L ≥ 0; it counts for the gate when the crossing point (linear interpolation between the two
/// truth samples around it) lies inside the inner square, |x_L|, |y_L| ≤ inner_m / 2.

#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::evaluation {

/// One gate as the evaluator sees it.
struct GateGeometry {
  std::string name;                            ///< the landmark's, for reports
  model::Vec3 p_w = model::Vec3::Zero();       ///< opening centre, origin of L [m]
  model::Quat q_wl = model::Quat::Identity();  ///< L → W
  double inner_m = 1.5;                        ///< side of the free square opening [m]
  /// A crossing of the gate's (infinite) plane farther than this from the centre, in x_L or y_L,
  /// is not an attempt at this gate (a path may cut a distant part of a yawed gate's plane on its
  /// way): it is ignored, and the gate stays the target [m].
  double capture_m = 4.0;
};

/// One truth sample: time and position of the body centre.
struct TrackSample {
  double t_s = 0.0;
  model::Vec3 p_w = model::Vec3::Zero();
};

/// The passage of one gate.
struct GateCrossing {
  double t_s = 0.0;                        ///< interpolated time of the crossing [s]
  model::Vec2 at_l = model::Vec2::Zero();  ///< crossing point (x_L, y_L) [m]
  bool inside = false;                     ///< within the inner square
  /// Distance from the crossing point to the nearest edge of the inner square (negative
  /// outside) [m].
  double margin_m = 0.0;
};

/// The gates' passages in course order. Gate k is only the target after gate k − 1 was crossed
/// (inside or not); the result holds one entry per gate attempted, so a course is flown when it
/// has gates.size() entries and every one is inside. Samples must be in time order.
std::vector<GateCrossing> gateCrossings(const std::vector<TrackSample>& track,
                                        const std::vector<GateGeometry>& gates);

/// True when `crossings` passes every one of `num_gates` gates inside its opening.
bool courseFlown(const std::vector<GateCrossing>& crossings, std::size_t num_gates);

}  // namespace pcvpc::evaluation
