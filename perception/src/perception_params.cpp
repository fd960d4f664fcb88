#include "pcvpc/perception/perception_params.hpp"

#include "pcvpc/params/params.hpp"

namespace pcvpc::perception {

void PerceptionParams::load(params::ParamReader& r) { params::readFields(r, *this); }

double PerceptionParams::tagSizeOf(int id) const {
  if (tag_sizes_m.empty()) return tag_size_m;
  const auto it = std::find(accepted_ids.begin(), accepted_ids.end(), id);
  if (it == accepted_ids.end()) return tag_size_m;
  return tag_sizes_m[static_cast<std::size_t>(it - accepted_ids.begin())];
}

void PerceptionParams::validate() const { params::validate(*this, "perception params"); }

}  // namespace pcvpc::perception
