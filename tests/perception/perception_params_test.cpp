#include <gtest/gtest.h>

#include <string>

#include "pcvpc/params/params.hpp"
#include "pcvpc/perception/perception_params.hpp"

namespace pcvpc::perception {
namespace {

using params::ConfigError;
using params::loadParams;
using params::loadParamsFromString;

std::string errorOf(const std::string& yaml) {
  try {
    loadParamsFromString<PerceptionParams>(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PerceptionParams, ShippedConfigEqualsTheBuiltInDefaults) {
  const PerceptionParams d;
  const auto p =
      loadParams<PerceptionParams>(std::string(PCVPC_SOURCE_DIR) + "/config/perception.yaml");
  EXPECT_EQ(p.family, d.family);
  EXPECT_EQ(p.accepted_ids, d.accepted_ids);
  EXPECT_EQ(p.tag_size_m, d.tag_size_m);
  EXPECT_EQ(p.tag_sizes_m, d.tag_sizes_m);
  EXPECT_EQ(p.target_id, d.target_id);
  EXPECT_EQ(p.quad_decimate, d.quad_decimate);
  EXPECT_EQ(p.quad_sigma, d.quad_sigma);
  EXPECT_EQ(p.nthreads, d.nthreads);
  EXPECT_EQ(p.refine_edges, d.refine_edges);
  EXPECT_EQ(p.decode_sharpening, d.decode_sharpening);
  EXPECT_EQ(p.quad_min_cluster_pixels, d.quad_min_cluster_pixels);
  EXPECT_EQ(p.quad_min_white_black_diff, d.quad_min_white_black_diff);
  EXPECT_EQ(p.quad_max_line_fit_mse, d.quad_max_line_fit_mse);
  EXPECT_EQ(p.min_decision_margin, d.min_decision_margin);
  EXPECT_EQ(p.max_hamming, d.max_hamming);
  EXPECT_EQ(p.max_reprojection_error_px, d.max_reprojection_error_px);
  EXPECT_EQ(p.refine_corners, d.refine_corners);
  EXPECT_EQ(p.rectify_fallback, d.rectify_fallback);
  EXPECT_EQ(p.pose_method, d.pose_method);
  EXPECT_EQ(p.pose_refine_lm, d.pose_refine_lm);
}

TEST(PerceptionParams, ReadsEveryKey) {
  const auto p = loadParamsFromString<PerceptionParams>(R"(
family: tag25h9
accepted_ids: [3, 7]
tag_size_m: 0.5
quad_decimate: 1.5
quad_sigma: 0.8
nthreads: 2
refine_edges: false
decode_sharpening: 0.5
quad_min_cluster_pixels: 9
quad_min_white_black_diff: 12
quad_max_line_fit_mse: 20
min_decision_margin: 35
max_hamming: 0
max_reprojection_error_px: 1.5
refine_corners: distorted
rectify_fallback: false
pose_method: apriltag
pose_refine_lm: false
)");
  EXPECT_EQ(p.family, "tag25h9");
  EXPECT_EQ(p.accepted_ids, (std::vector<int>{3, 7}));
  EXPECT_DOUBLE_EQ(p.tag_size_m, 0.5);
  EXPECT_DOUBLE_EQ(p.quad_decimate, 1.5);
  EXPECT_DOUBLE_EQ(p.quad_sigma, 0.8);
  EXPECT_EQ(p.nthreads, 2);
  EXPECT_FALSE(p.refine_edges);
  EXPECT_DOUBLE_EQ(p.decode_sharpening, 0.5);
  EXPECT_EQ(p.quad_min_cluster_pixels, 9);
  EXPECT_EQ(p.quad_min_white_black_diff, 12);
  EXPECT_DOUBLE_EQ(p.quad_max_line_fit_mse, 20);
  EXPECT_DOUBLE_EQ(p.min_decision_margin, 35);
  EXPECT_EQ(p.max_hamming, 0);
  EXPECT_DOUBLE_EQ(p.max_reprojection_error_px, 1.5);
  EXPECT_EQ(p.refine_corners, "distorted");
  EXPECT_FALSE(p.rectify_fallback);
  EXPECT_EQ(p.pose_method, "apriltag");
  EXPECT_FALSE(p.pose_refine_lm);
}

TEST(PerceptionParams, BadValuesNameTheFileAndKey) {
  EXPECT_NE(errorOf("quad_decimate: 0.5").find("quad_decimate"), std::string::npos);
  EXPECT_NE(errorOf("quad_decimate: 0.5").find("test.yaml"), std::string::npos);
  EXPECT_NE(errorOf("family: tag99h9").find("family"), std::string::npos);
  EXPECT_NE(errorOf("pose_method: epnp").find("pose_method"), std::string::npos);
  EXPECT_NE(errorOf("accepted_ids: [0.5]").find("accepted_ids"), std::string::npos);
  EXPECT_NE(errorOf("accepted_ids: []").find("accepted_ids"), std::string::npos);
  EXPECT_NE(errorOf("max_hamming: 3").find("max_hamming"), std::string::npos);
  EXPECT_NE(errorOf("tag_size_m: .nan").find("tag_size_m"), std::string::npos);
  EXPECT_NE(errorOf("refine_corners: sometimes").find("refine_corners"), std::string::npos);
  EXPECT_NE(errorOf("quad_decimat: 2").find("quad_decimat"), std::string::npos);  // unknown key
  EXPECT_EQ(errorOf("quad_decimate: 3"), "");
}

TEST(PerceptionParams, PerTagSizesAndTheTargetMustMatchTheAcceptedIds) {
  const auto p = loadParamsFromString<PerceptionParams>(
      "accepted_ids: [4, 2, 9]\ntag_sizes_m: [0.8, 0.5, 1.2]\ntarget_id: 9\n");
  EXPECT_EQ(p.targetId(), 9);
  EXPECT_EQ(p.tagSizeOf(4), 0.8);
  EXPECT_EQ(p.tagSizeOf(2), 0.5);
  EXPECT_EQ(p.tagSizeOf(9), 1.2);
  const auto q = loadParamsFromString<PerceptionParams>("accepted_ids: [4, 2]\ntag_size_m: 0.6\n");
  EXPECT_EQ(q.targetId(), 4);  // target_id -1: the first accepted id
  EXPECT_EQ(q.tagSizeOf(2), 0.6);
  const auto expectError = [](const std::string& yaml, const std::string& key,
                              const std::string& why) {
    const std::string e = errorOf(yaml);
    EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_NE(e.find(why), std::string::npos) << e;
  };
  expectError("accepted_ids: [4, 2]\ntag_sizes_m: [0.8]", "tag_sizes_m", "one entry per");
  expectError("accepted_ids: [4, 2]\ntag_sizes_m: [0.8, 0]", "tag_sizes_m", "[0.001, 100]");
  expectError("accepted_ids: [4, 2]\ntarget_id: 3", "target_id", "one of accepted_ids");
  expectError("target_id: -2", "target_id", "[-1, 1000000]");
  expectError("accepted_ids: [4, 2, 4]", "accepted_ids", "distinct");
  // Built in code: the same checks.
  PerceptionParams c;
  c.accepted_ids = {1, 2};
  c.target_id = 5;
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(PerceptionParams, TheBundleListsAcceptedIdsWithTheTargetAndAUnitPoseEach) {
  const auto p = loadParamsFromString<PerceptionParams>(
      "accepted_ids: [20, 21, 5]\ntag_sizes_m: [1.0, 0.5, 0.8]\nbundle_ids: [21, 20]\n"
      "bundle_poses_l: [1, 0, 0, 0, 1, 0, 0,   0, 0, -0.5, 1, 0, 0, 0]\n");
  EXPECT_TRUE(p.bundleOn());
  const std::vector<BundleTag> b = p.bundleTags();
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].id, 21);
  EXPECT_EQ(b[0].size_m, 0.5);
  EXPECT_EQ(b[0].p_l, model::Vec3(1, 0, 0));
  EXPECT_EQ(b[1].id, 20);
  EXPECT_EQ(b[1].size_m, 1.0);
  EXPECT_EQ(b[1].p_l, model::Vec3(0, 0, -0.5));
  EXPECT_FALSE(PerceptionParams().bundleOn());  // off by default: the paper's single tag
  const auto expectError = [](const std::string& yaml, const std::string& key,
                              const std::string& why) {
    const std::string e = errorOf(yaml);
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_NE(e.find(why), std::string::npos) << e;
  };
  const std::string ids = "accepted_ids: [20, 21]\n";
  expectError(ids + "bundle_ids: [21, 22]\nbundle_poses_l: [0,0,0,1,0,0,0, 0,0,0,1,0,0,0]",
              "bundle_ids", "one of accepted_ids");
  expectError(ids + "bundle_ids: [21]\nbundle_poses_l: [0,0,0,1,0,0,0]", "bundle_ids",
              "contain the target");
  expectError(ids + "bundle_ids: [20, 20]\nbundle_poses_l: [0,0,0,1,0,0,0, 0,0,0,1,0,0,0]",
              "bundle_ids", "distinct");
  expectError(ids + "bundle_ids: [20]\nbundle_poses_l: [0,0,0,1,0,0]", "bundle_poses_l",
              "7 numbers");
  expectError(ids + "bundle_ids: [20]\nbundle_poses_l: [0,0,0,1,0,0.1,0]", "bundle_poses_l",
              "unit norm");
  expectError(ids + "bundle_max_obliquity_deg: 95", "bundle_max_obliquity_deg", "[0, 90]");
  expectError(ids + "bundle_weighting: area", "bundle_weighting", "edge_cos4");
}

}  // namespace
}  // namespace pcvpc::perception
