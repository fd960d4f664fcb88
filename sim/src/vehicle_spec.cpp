#include "pcvpc/sim/vehicle_spec.hpp"

#include <yaml-cpp/yaml.h>

#include <string>

#include "pcvpc/model/camera.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::sim {
namespace {

const char* const kMountNodes[] = {"sim", "estimator", "controller"};
const char* const kCameraKeys[] = {"width_px", "height_px", "fx_px",
                                   "fy_px",    "cx_px",     "cy_px",
                                   "distortion", "distortion_model", "distortion_ext"};
// The nodes that model the camera: the sim renders through it, the controller clamps its FOV
// bound to it.
const char* const kCameraNodes[] = {"sim", "controller"};

std::string listText(const double* v, std::size_t n) {
  std::string out = "[";
  for (std::size_t i = 0; i < n; ++i) out += (i ? ", " : "") + params::numberText(v[i]);
  return out + "]";
}

}  // namespace

void VehicleSpec::load(params::ParamReader& r) {
  if (r.has("camera_info")) {
    r.fail("camera_info",
           "calibration files are not read yet: give the intrinsics and lens under "
           "vehicle.camera (width_px, height_px, fx_px, fy_px, cx_px, cy_px, distortion, "
           "distortion_model, distortion_ext)");
  }
  params::readFields(r, *this);
}

bool VehicleSpec::empty() const { return assignments().empty(); }

std::vector<std::string> VehicleSpec::keys() {
  std::vector<std::string> out = {"camera_mount.q_bc", "camera_mount.uptilt_deg",
                                  "camera_mount.p_cb_b"};
  for (const char* k : kCameraKeys) out.push_back(std::string("camera.") + k);
  out.insert(out.end(), {"mass_kg", "rotor_max_thrust_n", "thrust_max_m_s2"});
  return out;
}

std::vector<std::string> VehicleSpec::nodeKeysOf(const std::string& vehicle_key) {
  std::vector<std::string> out;
  const auto on_mount = [&](const char* field) {
    for (const char* node : kMountNodes) out.push_back(std::string(node) + ".camera_mount." + field);
  };
  if (vehicle_key == "camera_mount.q_bc" || vehicle_key == "camera_mount.uptilt_deg") {
    on_mount("q_bc");
  } else if (vehicle_key == "camera_mount.p_cb_b") {
    on_mount("p_cb_b");
  } else if (vehicle_key == "mass_kg") {
    out.push_back("sim.vehicle.mass_kg");
  } else if (vehicle_key == "rotor_max_thrust_n") {
    out.push_back("sim.motors.max_thrust_n");
  } else if (vehicle_key == "thrust_max_m_s2") {
    out.push_back("controller.ocp.thrust_max_m_s2");
  } else {
    for (const char* k : kCameraKeys) {
      if (vehicle_key != std::string("camera.") + k) continue;
      for (const char* node : kCameraNodes) out.push_back(std::string(node) + ".camera." + k);
    }
  }
  return out;
}

std::vector<VehicleSpec::Assignment> VehicleSpec::assignments() const {
  std::vector<Assignment> out;
  const auto set = [&](const std::string& vehicle_key, const std::string& value) {
    for (const std::string& node_key : nodeKeysOf(vehicle_key)) {
      out.push_back({vehicle_key, node_key, value});
    }
  };
  const auto quat = [](const model::Quat& q) {
    const double wxyz[] = {q.w(), q.x(), q.y(), q.z()};
    return listText(wxyz, 4);
  };
  if (camera_mount.q_bc) set("camera_mount.q_bc", quat(*camera_mount.q_bc));
  if (camera_mount.uptilt_rad) {
    // The same rotation for every node: the default forward mount turned up (model::tiltedUp).
    set("camera_mount.uptilt_deg",
        quat(model::tiltedUp(model::CameraMount(), *camera_mount.uptilt_rad).q_bc));
  }
  if (camera_mount.p_cb_b) set("camera_mount.p_cb_b", listText(camera_mount.p_cb_b->data(), 3));
  const VehicleCameraSpec& c = camera;
  if (c.width_px) set("camera.width_px", std::to_string(*c.width_px));
  if (c.height_px) set("camera.height_px", std::to_string(*c.height_px));
  if (c.fx_px) set("camera.fx_px", params::numberText(*c.fx_px));
  if (c.fy_px) set("camera.fy_px", params::numberText(*c.fy_px));
  if (c.cx_px) set("camera.cx_px", params::numberText(*c.cx_px));
  if (c.cy_px) set("camera.cy_px", params::numberText(*c.cy_px));
  if (c.distortion) set("camera.distortion", listText(c.distortion->data(), 5));
  if (c.distortion_model) set("camera.distortion_model", *c.distortion_model);
  if (c.distortion_ext) set("camera.distortion_ext", listText(c.distortion_ext->data(), 8));
  if (mass_kg) set("mass_kg", params::numberText(*mass_kg));
  if (rotor_max_thrust_n) set("rotor_max_thrust_n", params::numberText(*rotor_max_thrust_n));
  if (thrust_max_m_s2) set("thrust_max_m_s2", params::numberText(*thrust_max_m_s2));
  return out;
}

std::string VehicleSpec::nodeYaml(const std::string& node) const {
  const std::string prefix = node + ".";
  YAML::Node root(YAML::NodeType::Map);
  bool any = false;
  for (const Assignment& a : assignments()) {
    if (a.node_key.compare(0, prefix.size(), prefix) != 0) continue;
    any = true;
    const std::string key = a.node_key.substr(prefix.size());
    YAML::Node at = root;
    std::size_t start = 0;
    for (std::size_t dot = key.find('.'); dot != std::string::npos;
         start = dot + 1, dot = key.find('.', start)) {
      const std::string part = key.substr(start, dot - start);
      if (!at[part].IsDefined()) at[part] = YAML::Node(YAML::NodeType::Map);
      at.reset(at[part]);
    }
    at[key.substr(start)] = YAML::Load(a.value);
  }
  if (!any) return "";
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

}  // namespace pcvpc::sim
