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

std::vector<BundleTag> PerceptionParams::bundleTags() const {
  std::vector<BundleTag> out;
  for (std::size_t i = 0; i < bundle_ids.size() && 7 * i + 7 <= bundle_poses_l.size(); ++i) {
    const double* b = &bundle_poses_l[7 * i];
    BundleTag t;
    t.id = bundle_ids[i];
    t.size_m = tagSizeOf(t.id);
    t.p_l = model::Vec3(b[0], b[1], b[2]);
    t.q_lt = model::Quat(b[3], b[4], b[5], b[6]).normalized();
    out.push_back(t);
  }
  return out;
}

void PerceptionParams::validate() const { params::validate(*this, "perception params"); }

}  // namespace pcvpc::perception
