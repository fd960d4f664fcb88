#pragma once
/// @file
/// A course through gates: a C¹ path from a start point through each gate's opening centre along
/// the gate normal, in order, and on past the last gate, flown with one speed profile from rest
/// to rest (the thrust-limited one of trajectory.hpp for a gate sequence).
///
/// Path: knots P_0 = start, P_i = opening centre of gate i (i = 1..n), P_{n+1} = P_n + exit_m z_n.
/// Knot tangents: T_0 = (P_1 − P_0)/|P_1 − P_0|, T_i = z_i (the normal of gate i, the direction of
/// passage), T_{n+1} = z_n. Segment i (P_i → P_{i+1}) is the cubic Hermite curve
///     p(u) = h00 P_i + h10 L_i T_i + h01 P_{i+1} + h11 L_i T_{i+1},   u ∈ [0, 1],
/// L_i = |P_{i+1} − P_i| (tangent scale = chord: no loops for turns below ~120°). The path is
/// parametrised by arc length through a table of each segment (kSamplesPerSegment chords).
/// Heading: the horizontal direction of the tangent heading_lookahead_m further along the path
/// (the heading leads the turn, so that the next gate's tag comes into view early); at the end of
/// the path the last tangent.
///
/// Positions are in whatever frame the caller uses (the controller: relative to its first target
/// tag, world-aligned axes; the plant side: the world).

#include <memory>
#include <vector>

#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::model {

struct GateCourseSpec {
  Vec3 start_w = Vec3::Zero();       ///< path start (at rest) [m]
  std::vector<Vec3> gate_centres_w;  ///< opening centres, in the order of passage [m]
  std::vector<Vec3> gate_normals_w;  ///< z_L of each gate: the direction of passage [-]
  double exit_m = 4.0;               ///< straight run past the last gate (the vehicle stops) [m]
  double heading_lookahead_m = 2.0;  ///< the heading is the tangent this far ahead [m]
  double v_max_mps = 4.0;            ///< speed cap [m/s]
  double ramp_fraction = 0.3;        ///< trapezoid only
  ProfileSpec profile;               ///< thrust-limited for a gate sequence
};

class GateCourseTrajectory : public Trajectory {
 public:
  /// Throws std::invalid_argument without gates, with mismatched lists or coincident knots.
  explicit GateCourseTrajectory(const GateCourseSpec& spec);
  TrajectorySample sample(double t) const override;
  double duration() const override { return profile_->duration(); }

  double length() const { return cumulative_.back(); }
  std::size_t numGates() const { return spec_.gate_centres_w.size(); }
  /// Arc length of gate i's opening centre (i = 0..n−1) [m].
  double gateArcLength(std::size_t i) const { return knot_s_[i + 1]; }
  /// Trajectory time at which the reference passes gate i [s].
  double gateTime(std::size_t i) const;
  /// Position, tangent T = dp/ds and curvature κ = d²p/ds² at arc length s (clamped) [m, -, 1/m].
  void geometryAt(double s, Vec3* p, Vec3* tangent, Vec3* curvature) const;
  /// Reference heading at arc length s [rad].
  double headingAt(double s) const;
  static constexpr int kSamplesPerSegment = 400;

 private:
  /// Segment and Hermite parameter u of arc length s.
  void locate(double s, int* seg, double* u) const;
  GateCourseSpec spec_;
  std::vector<Vec3> knots_, tangents_;
  std::vector<double> knot_s_;      // arc length at each knot
  std::vector<double> cumulative_;  // arc length at each table sample, all segments
  std::shared_ptr<const SpeedProfile> profile_;
};

}  // namespace pcvpc::model
