#include "pcvpc/controller/controller_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

void ControllerParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void ControllerParams::validate() const { params::validate(*this, "controller params"); }

ControllerParams withMissionFormulation(ControllerParams params) {
  const Formulation best = bestFormulation(params.mission);
  params.ocp.landmark_orientation_objective.derive(best.landmark_orientation_objective);
  params.ocp.heading_virtual_camera.derive(best.heading_virtual_camera);
  return params;
}

}  // namespace pcvpc::controller
