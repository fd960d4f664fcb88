#pragma once
/// @file
/// The vehicle a scenario flies (its `vehicle:` section, DESIGN §11 "A flight is one file"): the
/// facts about the airframe and its camera that several nodes must agree on, each given once.
/// Every key is optional; a key that is given sets the same value on every node key it maps to
/// (VehicleSpec::assignments), and runner::stackFor loads those values over the base params of
/// each node with that node's own declared ranges:
///
///   vehicle:
///     camera_mount:
///       uptilt_deg: 20        # or q_bc: [w, x, y, z]; → {sim,estimator,controller}.camera_mount.q_bc
///       p_cb_b: [0.1, 0, 0.05] # camera centre in B [m] → {sim,estimator,controller}.camera_mount.p_cb_b
///     camera:                 # intrinsics and lens, model::CameraIntrinsics' keys → sim.camera.*
///       width_px: 640         # and controller.camera.* (its FOV bound is clamped to the lens;
///                             # perception and the evaluation take K from each CAMERA message)
///       height_px: 480
///       fx_px: 268.5
///       fy_px: 268.5
///       cx_px: 319.5
///       cy_px: 239.5
///       distortion: [0, 0, 0, 0, 0]   # plumb-bob k1, k2, p1, p2, k3
///       distortion_model: plumb_bob   # or rational_polynomial, equidistant (read distortion_ext)
///       distortion_ext: [0, 0, 0, 0, 0, 0, 0, 0]  # rational k1..k6 order, or equidistant k1..k4
///     mass_kg: 1.5            # → sim.vehicle.mass_kg
///     rotor_max_thrust_n: 6.0 # per rotor → sim.motors.max_thrust_n
///     thrust_max_m_s2: 16.0   # collective c_max → controller.ocp.thrust_max_m_s2
///
/// `uptilt_deg` is the forward-looking mount of DESIGN §2 turned up about the body's y axis
/// (model::tiltedUp), the same q_bc for all three nodes. A scenario's node sections may not set a
/// node key that its vehicle sets (Scenario::load names both keys). `camera_info: FILE` (a ROS /
/// OpenCV calibration file) has its place in this section but is not read yet: it is refused with
/// that reason rather than taken for an unknown key.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::params {
class ParamReader;
}

namespace pcvpc::sim {

/// `vehicle.camera_mount`: the camera's pose on the body.
struct VehicleMountSpec {
  std::optional<model::Quat> q_bc;   ///< camera -> body
  std::optional<double> uptilt_rad;  ///< YAML uptilt_deg: the forward mount tilted up [rad]
  std::optional<model::Vec3> p_cb_b;  ///< camera centre in B [m]

  template <class V>
  void visit(V& v) {
    v.quaternion("q_bc", q_bc, "camera -> body rotation [w, x, y, z] (not with uptilt_deg)");
    v.degrees("uptilt_deg", uptilt_rad, -90.0, 90.0,
              "the forward-looking mount (DESIGN §2) with its optical axis turned up about y_B "
              "(model::tiltedUp; not with q_bc) [deg]");
    v.check("uptilt_deg", !(q_bc && uptilt_rad), "give either q_bc or uptilt_deg, not both");
    v.field("p_cb_b", p_cb_b, -10.0, 10.0, "camera centre in B, p_b^{cb} [m]");
  }
};

/// `vehicle.camera`: the keys of model::CameraIntrinsics with their ranges, each optional.
struct VehicleCameraSpec {
  std::optional<int> width_px;
  std::optional<int> height_px;
  std::optional<double> fx_px;
  std::optional<double> fy_px;
  std::optional<double> cx_px;
  std::optional<double> cy_px;
  std::optional<std::array<double, 5>> distortion;
  std::optional<std::string> distortion_model;
  std::optional<std::array<double, 8>> distortion_ext;

  template <class V>
  void visit(V& v) {
    v.field("width_px", width_px, 1, 100000, "image width [px]");
    v.field("height_px", height_px, 1, 100000, "image height [px]");
    v.field("fx_px", fx_px, 1e-3, 1e6, "focal length x [px]");
    v.field("fy_px", fy_px, 1e-3, 1e6, "focal length y [px]");
    v.field("cx_px", cx_px, -1e6, 1e6, "principal point x [px]");
    v.field("cy_px", cy_px, -1e6, 1e6, "principal point y [px]");
    v.field("distortion", distortion, -100.0, 100.0, "plumb-bob k1, k2, p1, p2, k3 [-]");
    v.choice("distortion_model", distortion_model,
             {"plumb_bob", "rational_polynomial", "equidistant"},
             "lens model (plumb_bob reads distortion, the others distortion_ext)");
    v.field("distortion_ext", distortion_ext, -100.0, 100.0,
            "rational_polynomial k1 k2 p1 p2 k3 k4 k5 k6, or equidistant k1 k2 k3 k4 0 0 0 0 [-]");
  }
};

/// A scenario's `vehicle:` section (see the file comment for the schema and what each key sets).
struct VehicleSpec {
  VehicleMountSpec camera_mount;
  VehicleCameraSpec camera;
  std::optional<double> mass_kg;             ///< [kg]
  std::optional<double> rotor_max_thrust_n;  ///< per rotor [N]
  std::optional<double> thrust_max_m_s2;     ///< the controller's collective bound c_max [m/s²]

  template <class V>
  void visit(V& v) {
    v.section("camera_mount", camera_mount, "Camera pose on the body (sim, estimator, controller).");
    v.section("camera", camera, "Camera intrinsics and lens (the sim's camera; CAMERA carries them).");
    v.field("mass_kg", mass_kg, 0.01, 100.0, "vehicle mass (sim.vehicle.mass_kg) [kg]");
    v.field("rotor_max_thrust_n", rotor_max_thrust_n, 0.01, 1000.0,
            "largest thrust of each rotor (sim.motors.max_thrust_n) [N]");
    v.field("thrust_max_m_s2", thrust_max_m_s2, 1.0, 100.0,
            "collective thrust bound c_max the controller plans with "
            "(controller.ocp.thrust_max_m_s2) [m/s²]");
  }

  /// Reads the section (keys and ranges as visit declares; camera_info refused with its reason).
  void load(params::ParamReader& r);
  /// True when the section gives no key.
  bool empty() const;

  /// One node key a vehicle key sets, and the value as YAML text (exact: it loads back bit for
  /// bit). `vehicle_key` is dotted under `vehicle:` ("camera_mount.uptilt_deg"), `node_key` under
  /// the stack ("controller.camera_mount.q_bc").
  struct Assignment {
    std::string vehicle_key;
    std::string node_key;
    std::string value;
  };
  /// Every node key the given keys set, in the schema's order.
  std::vector<Assignment> assignments() const;
  /// The keys the vehicle sets on component `node` ("sim", "estimator", "controller") as a file
  /// of that component's params (YAML text; empty when it sets none there).
  std::string nodeYaml(const std::string& node) const;
  /// The node keys vehicle key `vehicle_key` (dotted, without "vehicle.") sets; empty for a key
  /// the schema does not have.
  static std::vector<std::string> nodeKeysOf(const std::string& vehicle_key);
  /// Every key of the schema (dotted, without "vehicle."), in its order.
  static std::vector<std::string> keys();
};

}  // namespace pcvpc::sim
