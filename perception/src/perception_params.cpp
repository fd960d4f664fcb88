#include "pcvpc/perception/perception_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::perception {

void PerceptionParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void PerceptionParams::validate() const { params::validate(*this, "perception params"); }

}  // namespace pcvpc::perception
