#pragma once
/// @file
/// What the vehicle is asked to fly, as one description shared by the scenario files (the
/// `mission:` section, DESIGN §7) and the controller's params (its `mission:` section is copied
/// from the scenario). Every position in it is relative to the landmark centre, in world-aligned
/// axes (x_W, y_W, z_W): the controller never learns where the landmark, or the vehicle, is in
/// the world; only the reference heading is a world quantity, as in the paper.

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"
#include "pcvpc/model/trajectory.hpp"

namespace pcvpc::model {

/// A horizontal circular arc (or full circles) around a centre given relative to the landmark.
/// The paper's quarter circle is the default: centred on the landmark, r = 8 m, 135° → 225°.
struct ArcPath {
  Vec2 centre_l = Vec2::Zero();        ///< arc centre − landmark centre, horizontal [m]
  double height_m = 0.0;               ///< arc altitude − landmark altitude [m]
  double radius_m = 8.0;               ///< [m]
  double phi_start_rad = 0.75 * M_PI;  ///< angle of the start about +z_W from +x_W [rad]
  double phi_end_rad = 1.25 * M_PI;    ///< angle of the end; |end − start| = 360° is a circle
  std::string heading = "landmark";    ///< landmark: face the landmark; fixed: heading_rad
  double heading_rad = 0.0;            ///< heading for `fixed`, 0 faces +x_W [rad]

  template <class V>
  void visit(V& v) {
    v.field("centre_l", centre_l, -1e4, 1e4,
            "arc centre relative to the landmark centre, horizontal (x_W, y_W) [m]");
    v.field("height_m", height_m, -1e3, 1e3, "arc altitude relative to the landmark centre [m]");
    v.field("radius_m", radius_m, 0.1, 1e3, "[m]");
    v.degrees("phi_start_deg", phi_start_rad, -720.0, 720.0,
              "start: angle of the position about the centre, from +x_W towards +y_W [deg]");
    v.degrees("phi_end_deg", phi_end_rad, -720.0, 720.0,
              "end angle; passes alternate start → end → start; 360° apart is a full circle [deg]");
    v.check("phi_end_deg", std::abs(phi_end_rad - phi_start_rad) > 1e-6,
            "must differ from phi_start_deg");
    v.choice("heading", heading, {"landmark", "fixed"},
             "landmark: face the landmark centre; fixed: keep heading_deg");
    v.degrees("heading_deg", heading_rad, -360.0, 360.0,
              "reference heading for heading: fixed, 0 faces +x_W [deg]");
  }
};

/// The vehicle a thrust-limited speed profile plans for (ThrustLimits). The controller checks
/// that it asks no more than its own OCP bounds allow.
struct ReferenceLimits {
  double thrust_max_m_s2 = 16.0;
  double drag_per_s = 0.1;
  double yaw_rate_max_rad_s = 1.5;
  double landmark_elevation_max_rad = M_PI / 2.0;
  double tilt_rate_max_rad_s = 0.0;

  template <class V>
  void visit(V& v) {
    v.field("thrust_max_m_s2", thrust_max_m_s2, 1.0, 100.0,
            "c_max the profile plans for; at most the controller's ocp.thrust_max_m_s2 [m/s²]");
    v.field("drag_per_s", drag_per_s, 0.0, 10.0,
            "linear drag / mass the profile plans for (the simulated vehicle: (0.05 + 0.10) N s/m "
            "/ 1.5 kg) [1/s]");
    v.field("yaw_rate_max_rad_s", yaw_rate_max_rad_s, 0.01, 20.0,
            "heading rate bound of the profile; at most ocp.omega_max_rad_s z [rad/s]");
    v.degrees("landmark_elevation_max_deg", landmark_elevation_max_rad, 0.0, 90.0,
              "largest elevation of the landmark above the body's x-y plane the profile may ask "
              "for, facing it (at a_t = 0 and where accelerating towards it): the camera's uptilt "
              "+ atan(-ocp.s_min y), less a margin, keeps it inside the top FOV bound; 90: none "
              "[deg]");
    v.field("tilt_rate_max_rad_s", tilt_rate_max_rad_s, 0.0, 50.0,
            "roll-pitch rate the profile may ask for, |d(f/|f|)/dt|: the minimum-time profile "
            "averaged in time until its steps of tangential acceleration tilt no faster (a path "
            "with continuous curvature only: arc, circle, orbit); at most the smaller of "
            "ocp.omega_max_rad_s x, y; 0: none [rad/s]");
  }
};

/// The mission: what the controller is asked to do, and, for the plant side, where the
/// reference trajectory lies once the landmark's world position is known.
struct MissionSpec {
  std::string type = "gate_reach";
  // gate_reach
  double d_star_m = 2.0;
  Vec2 s_star{0.0, 0.0};
  double gate_yaw_rad = 0.0;
  // trajectory
  std::string trajectory = "arc";
  ArcPath arc;
  // trajectory: orbit (full circles about the landmark centre, facing it)
  double orbit_radius_m = 6.0;
  double orbit_height_m = 1.5;
  int orbit_turns = 1;
  double orbit_start_rad = M_PI;
  std::string orbit_direction = "clockwise";
  std::vector<double> waypoints_l;
  double speed_mps = 8.0;
  int passes = 1;
  double ramp_fraction = 0.45;
  std::string speed_profile = "trapezoid";
  double thrust_margin_m_s2 = 1.0;
  ReferenceLimits reference_limits;
  // trajectory: gates (a gate sequence; the course map, relative to the first target tag)
  Vec3 course_start_l = Vec3::Zero();
  std::vector<double> course_gates_l;
  std::vector<double> course_tags_l;
  std::vector<int> course_tag_ids;
  double gate_exit_m = 4.0;
  double heading_lookahead_m = 2.0;
  double fov_release_margin = 0.1;
  double blind_distance_m = 4.0;
  // reference_image
  Vec3 ref_bearing_c{0.0, 0.0, 1.0};
  double ref_distance_m = 2.0;
  Quat ref_q_wb{1.0, 0.0, 0.0, 0.0};

  template <class V>
  void visit(V& v) {
    v.choice("type", type, {"gate_reach", "trajectory", "reference_image"},
             "gate_reach: s*, d* fixed; trajectory: virtual-camera references along a trajectory; "
             "reference_image: s*, d* from a detection, as in IBVS");
    v.field("d_star_m", d_star_m, 0.1, 1000.0, "gate reach: reference distance [m]");
    v.field("s_star", s_star, -5.0, 5.0,
            "gate reach: reference virtual-camera image coordinates (in the landmark frame's "
            "virtual camera with ocp.landmark_orientation_objective) [-]");
    v.degrees(
        "gate_yaw_deg", gate_yaw_rad, -180.0, 180.0,
        "gate reach: reference heading, 0 faces +x_W (stored in radians as gate_yaw_rad) [deg]");
    v.choice("trajectory", trajectory, {"arc", "orbit", "waypoints", "gates"},
             "arc: the `arc` section (circles too); orbit: orbit_turns full circles about the "
             "landmark centre (orbit_*), facing it; waypoints: polyline through waypoints_l, "
             "heading towards the landmark; gates: through each gate of the course map "
             "(course_*) along its normal, the reference expressed relative to the current target "
             "tag (gate_course.hpp)");
    v.section("arc", arc,
              "Trajectory arc, relative to the landmark; the default is the paper's quarter "
              "circle (DESIGN §7).");
    // An orbit is a horizontal circle centred above the landmark centre, flown turn after turn in
    // one direction with one speed profile from rest to rest (passes > 1 fly it back the other
    // way, as an arc's passes do), the reference heading facing the landmark centre.
    v.field("orbit_radius_m", orbit_radius_m, 0.1, 1e3,
            "orbit: horizontal distance from the landmark centre [m]");
    v.field("orbit_height_m", orbit_height_m, -1e3, 1e3,
            "orbit: altitude above the landmark centre; the landmark then lies atan(h / r) below "
            "the horizon, which the forward pitch of the turn, atan(v² / (r g)), tilts the camera "
            "towards [m]");
    v.field("orbit_turns", orbit_turns, 1, 100, "orbit: full circles per pass [-]");
    v.degrees("orbit_start_deg", orbit_start_rad, -360.0, 360.0,
              "orbit: azimuth of the start about the landmark centre, from +x_W towards +y_W "
              "[deg]");
    v.choice("orbit_direction", orbit_direction, {"clockwise", "anticlockwise"},
             "orbit: direction of travel seen from above (z_W up)");
    v.field("waypoints_l", waypoints_l, -1e4, 1e4,
            "waypoints relative to the landmark centre, world axes, flat x0, y0, z0, x1, ... [m]");
    v.check("waypoints_l", waypoints_l.size() % 3 == 0, "length must be a multiple of 3 (x, y, z)");
    v.check("waypoints_l",
            !(type == "trajectory" && trajectory == "waypoints" && waypoints_l.size() < 6),
            "need at least two waypoints for trajectory: waypoints");
    v.field("speed_mps", speed_mps, 0.01, 30.0, "trajectory: peak reference speed [m/s]");
    v.field("passes", passes, 1, 1000,
            "trajectory: number of passes (an arc alternates direction) [-]");
    v.field("ramp_fraction", ramp_fraction, 0.01, 0.5,
            "trapezoid: fraction of the path used for each of speed-up and slow-down [-]");
    v.choice("speed_profile", speed_profile, {"trapezoid", "thrust_limited"},
             "trapezoid: the paper's (infeasible above ~9.09 m/s on its quarter circle); "
             "thrust_limited: the minimum-time profile with thrust and heading rate within "
             "reference_limits, speed_mps as a cap");
    v.field("thrust_margin_m_s2", thrust_margin_m_s2, 0.0, 50.0,
            "thrust_limited: |specific thrust| ≤ thrust_max − margin; a trapezoid above that "
            "is reported infeasible [m/s²]");
    v.section("reference_limits", reference_limits,
              "The vehicle the thrust-limited profile plans for.");
    v.check("thrust_margin_m_s2", reference_limits.thrust_max_m_s2 - thrust_margin_m_s2 > kGravity,
            "reference_limits.thrust_max_m_s2 − thrust_margin_m_s2 must exceed gravity");
    // A curvature step (a polyline corner, a knot of the gate course's C¹ Hermite path) tilts
    // the thrust axis at once at any speed above zero.
    v.check(
        "reference_limits.tilt_rate_max_rad_s",
        reference_limits.tilt_rate_max_rad_s == 0.0 || trajectory == "arc" || trajectory == "orbit",
        "a tilt-rate bound needs a path with continuous curvature: trajectory arc (circles "
        "too) or orbit, or 0 (none)");
    // A gate sequence is a trajectory mission: a reference over time with the thrust-limited
    // profile, its feasibility check, the clock re-synchronisation and the trajectory evaluation
    // all apply unchanged; what is new is the path (through the gates) and that each node's
    // reference is expressed relative to the tag the estimate currently tracks.
    v.field("course_start_l", course_start_l, -1e4, 1e4,
            "gates: path start relative to the first target tag, world axes (a scenario derives "
            "it from initial.p_w) [m]");
    v.field("course_gates_l", course_gates_l, -1e4, 1e4,
            "gates: per gate in the order of passage, the opening centre relative to the first "
            "target tag (world axes) and the gate frame q_wl (w, x, y, z; z_L the direction of "
            "passage), flat, 7 values per gate (a scenario derives it from landmarks and "
            "landmark_order) [m, -]");
    v.check("course_gates_l", course_gates_l.size() % 7 == 0, "length must be a multiple of 7");
    v.field("course_tags_l", course_tags_l, -1e4, 1e4,
            "gates: per gate, its tag's centre relative to the first target tag (world axes) and "
            "the tag frame q_wt (w, x, y, z), flat, 7 values per gate [m, -]");
    v.check("course_tags_l", course_tags_l.size() == course_gates_l.size(),
            "must have as many entries as course_gates_l");
    v.field("course_tag_ids", course_tag_ids, 0, 1 << 20,
            "gates: the tag id of each gate, in the order of passage [-]");
    v.check("course_tag_ids", 7 * course_tag_ids.size() == course_gates_l.size(),
            "must have one id per gate of course_gates_l");
    v.field("gate_exit_m", gate_exit_m, 0.1, 100.0,
            "gates: straight run past the last gate, where the reference stops [m]");
    v.field("heading_lookahead_m", heading_lookahead_m, 0.0, 50.0,
            "gates: the reference heading is the path tangent this far ahead [m]");
    v.field("fov_release_margin", fov_release_margin, 0.0, 1.0,
            "gates: at nodes where the reference's own camera sees the current target tag outside "
            "the FOV bounds shrunk by this margin, that node's FOV constraint and image terms are "
            "released (the planned blind passage through a gate) [-]");
    v.field("blind_distance_m", blind_distance_m, 0.0, 100.0,
            "gates: a node is released only in a gate's passage: its reference nearer than this "
            "to the target tag, or past the target gate's plane (elsewhere, e.g. a hard "
            "acceleration at the start, the FOV constraint holds) [m]");
    v.field("ref_bearing_c", ref_bearing_c, -1.0, 1.0,
            "reference image: bearing of the tag in the real camera (loaded normalised) [-]");
    v.check("ref_bearing_c", ref_bearing_c.norm() >= 1e-6 && ref_bearing_c.z() > 0.0,
            "must be a direction in front of the camera (z > 0)");
    v.normalise(ref_bearing_c);
    v.field("ref_distance_m", ref_distance_m, 0.1, 1000.0,
            "reference image: distance at the reference image [m]");
    v.quaternion("ref_q_wb", ref_q_wb, "reference image: attitude at which it was taken");
  }
};

/// One gate of a `trajectory: gates` mission, relative to the first target tag (world axes).
struct CourseGate {
  Vec3 p_l = Vec3::Zero();       ///< opening centre [m]
  Quat q_wl = Quat::Identity();  ///< gate frame L → W (z_L: the direction of passage)
  int tag_id = -1;               ///< the gate's tag [-]
  Vec3 tag_p_l = Vec3::Zero();   ///< tag centre [m]
  Quat q_wt = Quat::Identity();  ///< tag frame T → W
};
/// The course map of a `trajectory: gates` mission (empty for other missions).
std::vector<CourseGate> courseGates(const MissionSpec& mission);

/// The speed profile `mission` asks for.
ProfileSpec profileSpec(const MissionSpec& mission);

/// The circle arc a `trajectory: orbit` mission flies, as an `arc` section: centred on the
/// landmark, orbit_height_m above it, from orbit_start_deg through orbit_turns · 360° in
/// orbit_direction, facing the landmark centre.
ArcPath orbitArc(const MissionSpec& mission);

/// The arc of `mission` (its `arc` section, or orbitArc for an orbit) with the landmark centre at
/// `landmark_p_w` (world frame).
ArcSpec arcSpec(const MissionSpec& mission, const Vec3& landmark_p_w);

/// The reference trajectory of a `trajectory` mission with the landmark centre at `landmark_p_w`:
/// the plant side passes the true landmark position, the controller passes zero (it only knows
/// the path relative to the landmark). nullptr for the other mission types.
std::unique_ptr<Trajectory> makeTrajectory(const MissionSpec& mission, const Vec3& landmark_p_w);

}  // namespace pcvpc::model
