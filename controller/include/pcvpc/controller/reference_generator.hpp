#pragma once
/// @file
/// Turns the mission into the OCP reference (s*, d*, v*, q*, u*) over the horizon (paper §IV-A,
/// DESIGN §5 "Reference generation"). The mission's positions are relative to the landmark centre
/// (world-aligned axes), so the generator works in that frame, p_l = 0: the controller knows
/// neither the landmark's nor the vehicle's position in the world.
///
/// - gate_reach: s* = mission.s_star (0), d* = mission.d_star_m, v* = 0, q* = level with yaw
///   gate_yaw (0: facing +x_W), u* = hover. In the landmark frame (setLandmarkFrame, with
///   ocp.landmark_orientation_objective): s* = mission.s_star in the landmark's virtual camera
///   (OcpProblem::setLandmarkFrame), q* = level, facing the tag along its normal in the estimated
///   world frame (gateNormalYaw): a biased heading rotates that frame and the goal with it.
/// - trajectory: at node k, t_k = t_mission + k dt, the trajectory sample (p, v, a, yaw), p
/// relative
///   to the landmark, gives a virtual camera at p with identity body attitude:
///       p_c* = q_bc⁻¹ ⊙ (p_l − p − p_b^{cb}),  s* = [p_c*]_z,  d* = |p_c*|,
///   v* = v, q* = attitude whose thrust axis is a − g_w with heading yaw, u* = (|a − g_w|, ω*) with
///   ω* = q*⁻¹ ⊙ (0, 0, yaw_rate).
/// - trajectory: gates (a gate sequence, model/gate_course.hpp): the same trajectory samples, on a
///   path through the course map relative to the first target tag, expressed relative to the
///   CURRENT target tag j (setTarget: the tag the estimate's feature is, state_estimate_t
///   target_id) at t_j: with the reference attitude R* = attitudeFromAcceleration(a, yaw) and the
///   camera at p_cam = p + R* p_b^{cb},
///       b = t_j − p_cam,   d* = |b|,   s* = [R_wt_j⁻¹ b]_z (landmark frame) or the virtual camera
///       feature of p − t_j (the paper's world-aligned camera).
///   In the landmark frame (ocp.landmark_orientation_objective) the world quantities v*, a* and
///   the heading are turned by δψ = yaw(q̂_wl) − yaw(q_wt_j), the heading of the estimated tag
///   frame minus the map's: a world heading error rotates the reference with the estimate's world,
///   so the path stays where the tag says it is. A node whose reference camera R_cb R*⁻¹ b sees
///   the tag outside the OCP's FOV bounds shrunk by mission.fov_release_margin, in a gate's
///   passage (nearer than mission.blind_distance_m to the tag, or past the gate's plane), is blind
///   (HorizonReference::blind): the passage under a gate's tag, flown on the model-predicted
///   feature, with the FOV constraint released there (it would make the passage infeasible).
/// - reference_image: s*, d* from a detection (bearing in the real camera at attitude ref_q_wb)
///   rotated into the virtual camera, v* = 0, q* = level with the heading of ref_q_wb.
///
/// [·]_z divides by the optical-axis component: a reference point at or behind the virtual
/// camera's image plane (bearing z below kMinBearingZ) has no image coordinates. Such an s* is
/// NaN, and generate() reports the reference unusable; the controller must not solve with it.

#include <memory>
#include <string>

#include "pcvpc/controller/controller_params.hpp"
#include "pcvpc/controller/ocp.hpp"
#include "pcvpc/model/mission.hpp"
#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::controller {

class ReferenceGenerator {
 public:
  /// What a trajectory mission's reference asks of the vehicle (specific thrust with the drag of
  /// mission.reference_limits, heading rate) against thrust_max − margin and the heading-rate
  /// bound. A thrust-limited profile meets them by construction (to the grid's accuracy); a
  /// trapezoid may not.
  struct ProfileCheck {
    bool infeasible = false;
    double required_thrust_m_s2 = 0.0;   ///< largest |a + g e_z + k_d v| along the trajectory
    double available_thrust_m_s2 = 0.0;  ///< thrust_max − margin
    double thrust_excess_m_s2 = 0.0;     ///< max(0, required − available)
    double required_yaw_rate_rad_s = 0.0;
    double at_time_s = 0.0;  ///< trajectory time of the thrust peak [s]
  };
  /// Thrust or heading rate beyond the limits by more than this counts as infeasible (the
  /// thrust-limited profile's grid error is far below it).
  static constexpr double kProfileTolerance = 0.02;

  /// Throws std::invalid_argument for an unusable mission (e.g. bad waypoints).
  ReferenceGenerator(const MissionParams& mission, const model::CameraMount& mount,
                     double gravity = model::kGravity);

  /// Smallest optical-axis component of a reference bearing with image coordinates (|s*| ≤ 1000,
  /// 0.06° in front of the image plane) [-].
  static constexpr double kMinBearingZ = 1e-3;

  /// Gate reach in the landmark frame: the heading reference becomes gateNormalYaw(q_wl) for the
  /// estimated landmark frame q_wl (L → W). A no-op for the other missions.
  void setLandmarkFrame(const Quat& q_wl);
  /// Heading of a vehicle facing the tag along its normal: the yaw of z_L = q_wl ⊙ e_z (into the
  /// tag) projected on the horizontal plane [rad].
  static double gateNormalYaw(const Quat& q_wl);

  /// Gate sequence: the OCP's FOV bounds, for the blind nodes (defaults: ocp defaults).
  void setFieldOfView(const Vec2& s_min, const Vec2& s_max, double n_z_min);
  /// Gate sequence: the index in the course of the tag the feature is (out of range: ignored).
  /// Forgets the landmark frame (it belonged to the previous tag).
  void setTarget(int index);
  int target() const { return target_; }
  /// Index in the course of tag `tag_id`, −1 when the mission is not a gate sequence or the id is
  /// not on it.
  int courseIndexOfTag(int tag_id) const;
  bool isGateSequence() const { return !course_.empty(); }
  const std::vector<model::CourseGate>& course() const { return course_; }
  /// Centre of the current target tag relative to the first one (world axes; zero but for a gate
  /// sequence) [m]: the trajectory's positions minus it are relative to the current target.
  Vec3 targetOffset() const;

  /// Trajectory missions (ocp.heading_virtual_camera): the virtual camera of s* is level with the
  /// reference heading at the start of each horizon instead of world-aligned, so that s* stays
  /// defined all around the landmark (an orbit facing its centre); off: the paper's camera.
  void setHeadingVirtualCamera(bool on) { heading_virtual_camera_ = on && type_ == 1; }
  bool headingVirtualCamera() const { return heading_virtual_camera_; }
  /// The virtual camera → W rotation of the horizon starting at mission time t [s]:
  /// yaw(ψ*(t)) ⊗ q_bc with the heading camera, q_bc (identity body attitude) otherwise.
  Quat virtualCameraFrame(double mission_time_s) const;

  /// Fills nodes 0..N of `out` for the horizon starting at mission time t [s] (clamped at 0).
  /// Returns false when the reference is unusable: a value non-finite, or s* NaN at a node whose
  /// reference point is at or behind the virtual camera's image plane.
  bool generate(double mission_time_s, int horizon, double dt_s, HorizonReference* out) const {
    return generate(model::TimeScale{mission_time_s, 1.0, 0.0}, horizon, dt_s, out);
  }
  /// The same on a scaled mission clock: node k samples the path at mission_clock.pathTime(k dt),
  /// its velocity, acceleration and heading rate scaled by the chain rule (model::sampleScaled).
  bool generate(const model::TimeScale& mission_clock, int horizon, double dt_s,
                HorizonReference* out) const;

  /// The trajectory of a trajectory mission, relative to the landmark centre (nullptr otherwise).
  const model::Trajectory* trajectory() const { return trajectory_.get(); }
  const MissionParams& mission() const { return mission_; }
  const ProfileCheck& profileCheck() const { return profile_check_; }
  /// One line saying by how much an infeasible profile exceeds the limits ("" when feasible).
  std::string profileWarning() const;

  /// Attitude q_wb whose body z axis is along a_w − g_w and whose heading is `yaw` [rad].
  static Quat attitudeFromAcceleration(const Vec3& a_w, double yaw,
                                       double gravity = model::kGravity);
  /// Virtual-camera feature (s*, d*) of a body at p_w with identity attitude; false (s* NaN) when
  /// the landmark is at or behind the virtual camera's image plane.
  static bool virtualCameraFeature(const Vec3& p_w, const Vec3& landmark_p_w,
                                   const model::CameraMount& mount, Vec2* s_star, double* d_star);
  /// Virtual-camera image coordinates of a bearing n_c seen by the real camera at attitude q_wb
  /// (NaN when it points at or behind the virtual camera's image plane).
  static Vec2 virtualImageOfBearing(const Vec3& n_c, const Quat& q_wb,
                                    const model::CameraMount& mount);

 private:
  MissionParams mission_;
  model::CameraMount mount_;
  double gravity_;
  std::unique_ptr<model::Trajectory> trajectory_;
  int type_;  // 0 gate reach, 1 trajectory, 2 reference image
  ProfileCheck profile_check_;
  // Gate sequence.
  std::vector<model::CourseGate> course_;
  int target_ = 0;
  bool has_frame_ = false;     // a landmark frame was set for the current target
  double yaw_correction_ = 0;  // δψ [rad]
  Vec2 fov_s_min_{-0.9, -0.5}, fov_s_max_{0.9, 0.5};
  double fov_n_z_min_ = 0.1;
  /// Node k of a gate sequence's reference from trajectory sample smp.
  bool gateNode(const model::TrajectorySample& smp, int k, HorizonReference* out) const;
  // Constant reference (gate reach, reference image).
  Vec2 s_const_;
  double d_const_;
  Quat q_const_;
  bool heading_virtual_camera_ = false;
};

}  // namespace pcvpc::controller
