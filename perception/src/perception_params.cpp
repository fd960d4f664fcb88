#include "pcvpc/perception/perception_params.hpp"

#include <cmath>
#include <string>

#include "pcvpc/params/params.hpp"

namespace pcvpc::perception {

void PerceptionParams::load(params::ParamReader& r) {
  r.read("family", family, {"tag36h11", "tag36h10", "tag25h9", "tag16h5"});
  if (r.has("accepted_ids")) {
    std::vector<double> ids;
    r.read("accepted_ids", ids, 0.0, 1e6, 1, 1000);
    accepted_ids.clear();
    for (double id : ids) {
      if (id != std::floor(id))
        r.fail("accepted_ids", "must be whole numbers, got " + std::to_string(id));
      accepted_ids.push_back(static_cast<int>(id));
    }
  }
  r.read("tag_size_m", tag_size_m, 1e-3, 100.0);
  r.read("quad_decimate", quad_decimate, 1.0, 8.0);
  r.read("quad_sigma", quad_sigma, 0.0, 10.0);
  r.read("nthreads", nthreads, 1, 64);
  r.read("refine_edges", refine_edges);
  r.read("decode_sharpening", decode_sharpening, 0.0, 10.0);
  r.read("quad_min_cluster_pixels", quad_min_cluster_pixels, 0, 100000);
  r.read("quad_min_white_black_diff", quad_min_white_black_diff, 0, 255);
  r.read("quad_max_line_fit_mse", quad_max_line_fit_mse, 0.0, 1000.0);
  r.read("min_decision_margin", min_decision_margin, 0.0, 1000.0);
  // bits_corrected = 3 builds a quick-decode table of hundreds of MB for tag36h11: not allowed.
  r.read("max_hamming", max_hamming, 0, 2);
  r.read("max_reprojection_error_px", max_reprojection_error_px, 1e-3, 1000.0);
  r.read("refine_corners", refine_corners, {"off", "distorted", "always"});
  r.read("rectify_fallback", rectify_fallback);
  r.read("pose_method", pose_method, {"ippe", "apriltag"});
  r.read("pose_refine_lm", pose_refine_lm);
}

}  // namespace pcvpc::perception
