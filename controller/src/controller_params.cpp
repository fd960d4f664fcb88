#include "pcvpc/controller/controller_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::controller {

void ControllerParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void ControllerParams::validate() const { params::validate(*this, "controller params"); }

}  // namespace pcvpc::controller
