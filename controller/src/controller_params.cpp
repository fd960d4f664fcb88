#include "pcvpc/controller/controller_params.hpp"

#include "pcvpc/model/fov_bound.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

void ControllerParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void ControllerParams::validate() const { params::validate(*this, "controller params"); }

ControllerParams withLensFovBound(const ControllerParams& params, std::string* warning) {
  if (warning) warning->clear();
  const model::PinholeCamera camera(params.camera);
  if (!camera.hasDistortion()) return params;
  const model::LensFovBound b = model::lensFovBound(camera, params.ocp.s_min, params.ocp.s_max);
  ControllerParams out = params;
  out.ocp.s_min = b.s_min;
  out.ocp.s_max = b.s_max;
  if (warning) *warning = b.warning;
  return out;
}

ControllerParams withMissionFormulation(ControllerParams params) {
  const Formulation best = bestFormulation(params.mission);
  params.ocp.landmark_orientation_objective.derive(best.landmark_orientation_objective);
  params.ocp.heading_virtual_camera.derive(best.heading_virtual_camera);
  return params;
}

}  // namespace pcvpc::controller
