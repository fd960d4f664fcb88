#include "pcvpc/sim/sim_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::sim {

void SimParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void SimParams::validate() const { params::validate(*this, "sim params"); }

}  // namespace pcvpc::sim
