#include "pcvpc/estimator/estimator_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::estimator {

void EstimatorParams::load(params::ParamReader& r) { params::readFields(r, *this); }

void EstimatorParams::validate() const { params::validate(*this, "estimator params"); }

}  // namespace pcvpc::estimator
