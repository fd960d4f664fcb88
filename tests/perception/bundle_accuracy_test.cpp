// The landmark bundle against truth: the square post of config/scenarios/orbit_post.yaml (four
// 1.0 m tags on the faces of a 1.25 m post) rendered by the simulator's renderer with pixel noise
// and blur, seen from 360 positions 1° apart on the orbit (r = 6 m, 1.5 m above the centre,
// facing the centre) × 10 noise seeds. The joint PnP's landmark centre bearing, distance and L
// orientation are compared with the truth, and with the same quantities from each single tag's
// own PnP (its pose turned into L's through its known pose in L) for the best tag of each view,
// chosen by truth: per view and error kind, the tag with the smallest median error over the seeds.
// (With bundle_weighting edge_length and no obliquity limit the joint estimate loses: bearing p95
// 0.034° against 0.026°, distance p95 9.1 mm against 6.9 mm.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "pcvpc/perception/bundle_pose.hpp"
#include "pcvpc/perception/perception_messages.hpp"
#include "pcvpc/perception/tag_perception.hpp"
#include "pcvpc/sim/renderer.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/sim/sim_params.hpp"

namespace pcvpc::perception {
namespace {

using model::Quat;
using model::Vec3;

constexpr double kRadToDeg = 180.0 / M_PI;

/// The bundle params of a sim landmark (what runner::perceptionFor builds for a flight).
PerceptionParams bundleParams(const sim::Landmark& l) {
  PerceptionParams p;
  p.accepted_ids.clear();
  for (const sim::TagSpec& t : l.tags) {
    p.accepted_ids.push_back(t.id);
    p.tag_sizes_m.push_back(t.size_m);
  }
  p.bundle_ids = l.tagIds();
  p.bundle_poses_l = l.tagPosesL();
  return p;
}

/// Errors of one landmark estimate against the truth.
struct Errors {
  double bearing_deg = 0.0;
  double distance_m = 0.0;
  double orientation_deg = 0.0;
  double get(int k) const { return k == 0 ? bearing_deg : (k == 1 ? distance_m : orientation_deg); }
};

Errors errorsOf(const Vec3& p_c, const Quat& q_cl, const Vec3& p_true, const Quat& q_true) {
  Errors e;
  e.bearing_deg = std::atan2(p_c.normalized().cross(p_true.normalized()).norm(),
                             p_c.normalized().dot(p_true.normalized())) *
                  kRadToDeg;
  e.distance_m = std::abs(p_c.norm() - p_true.norm());
  e.orientation_deg = q_cl.angularDistance(q_true) * kRadToDeg;
  return e;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(p / 100.0 * v.size()));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

double median(std::vector<double> v) { return percentile(std::move(v), 50.0); }

struct Sample {
  bool joint = false;
  int joint_tags = 0;
  Errors joint_err;
  std::map<int, Errors> single;  // tag id -> the landmark from that tag alone
};

struct OrbitResult {
  std::vector<std::vector<Sample>> views;  // [view][seed]
};

OrbitResult flyAround() {
  const sim::Scenario sc = sim::loadScenario("orbit_post");
  const sim::Landmark& post = sc.landmarks.front();
  const PerceptionParams params = bundleParams(post);
  TagPerception tp(params);
  const std::vector<BundleTag> bundle = params.bundleTags();
  sim::SimParams sp;
  sim::RenderParams rp = sp.render;
  rp.noise_sigma_dn = 4.0;
  rp.blur_sigma_px = 0.8;
  sim::SceneRenderer renderer(sp.camera, rp);
  std::vector<sim::SceneObject> scene;
  for (std::size_t i = 0; i < post.tags.size(); ++i) {
    const sim::LandmarkPose pose = post.tagPose(i);
    sim::SceneObject o;
    o.p_w = pose.p_w;
    o.q_w = pose.q_wl;
    o.tag_id = post.tags[i].id;
    o.tag_size_m = post.tags[i].size_m;
    scene.push_back(o);
  }
  constexpr double kRadiusM = 6.0, kHeightM = 1.5;
  OrbitResult out;
  image_t image;
  std::uint64_t seed = 0;
  for (int deg = 0; deg < 360; ++deg) {
    const double phi = deg * M_PI / 180.0;
    const Vec3 p_wb = post.p_w + Vec3(kRadiusM * std::cos(phi), kRadiusM * std::sin(phi), kHeightM);
    const Quat q_wb(Eigen::AngleAxisd(phi + M_PI, Vec3::UnitZ()));  // level, facing the centre
    Vec3 p_wc;
    Quat q_wc;
    sim::cameraPoseFromBody(p_wb, q_wb, sp.camera_mount, &p_wc, &q_wc);
    const Vec3 p_true = q_wc.conjugate() * (post.p_w - p_wc);
    const Quat q_true = (q_wc.conjugate() * post.q_wl).normalized();
    std::vector<Sample>& view = out.views.emplace_back();
    for (int s = 0; s < 10; ++s) {
      sim::RenderOptions opt;
      opt.noise_seed = ++seed;
      renderer.render(p_wc, q_wc, scene, &image, opt);
      image.utime = static_cast<std::int64_t>(seed) * 33333;
      image.seq = static_cast<std::int64_t>(seed);
      const TagDetection d = tp.process(*frameOf(image), image.utime);
      Sample& smp = view.emplace_back();
      smp.joint = d.detected;
      smp.joint_tags = d.landmark_tags;
      if (d.detected) smp.joint_err = errorsOf(d.p_lc_c, d.q_ct, p_true, q_true);
      for (const TagMeasurement& t : d.tags) {
        for (const BundleTag& b : bundle) {
          if (b.id != t.tag_id) continue;
          Vec3 p_l;
          Quat q_l;
          landmarkPoseFromTag(b, t.p_lc_c, t.q_ct, &p_l, &q_l);
          smp.single[t.tag_id] = errorsOf(p_l, q_l, p_true, q_true);
        }
      }
    }
  }
  return out;
}

/// Pooled errors of kind k: the joint estimate, and the best single tag of each view chosen by
/// truth (smallest median over the seeds among the tags found in at least half of them), over the
/// samples where that tag was found.
void pooled(const OrbitResult& r, int k, std::vector<double>* joint, std::vector<double>* best) {
  for (const std::vector<Sample>& view : r.views) {
    std::map<int, std::vector<double>> per_tag;
    for (const Sample& s : view) {
      for (const auto& [id, e] : s.single) per_tag[id].push_back(e.get(k));
    }
    int best_id = -1;
    double best_med = 0.0;
    for (const auto& [id, errs] : per_tag) {
      if (2 * errs.size() < view.size()) continue;
      const double m = median(errs);
      if (best_id < 0 || m < best_med) {
        best_id = id;
        best_med = m;
      }
    }
    if (best_id < 0) continue;
    for (const Sample& s : view) {
      const auto it = s.single.find(best_id);
      if (it == s.single.end() || !s.joint) continue;
      best->push_back(it->second.get(k));
      joint->push_back(s.joint_err.get(k));
    }
  }
}

TEST(BundleAccuracy, JointPnpIsNoWorseThanTheBestSingleTagAllAroundThePost) {
  const OrbitResult r = flyAround();
  int samples = 0, detected = 0, views_always = 0;
  std::map<int, int> tags_used;
  for (const std::vector<Sample>& view : r.views) {
    bool all = true;
    for (const Sample& s : view) {
      ++samples;
      detected += s.joint ? 1 : 0;
      all = all && s.joint;
      ++tags_used[s.joint_tags];
    }
    views_always += all ? 1 : 0;
  }
  std::printf("bundle: %d / %d frames detected, %d / 360 views in every seed; tags used:", detected,
              samples, views_always);
  for (const auto& [n, c] : tags_used) std::printf(" %d: %d", n, c);
  std::printf("\n");
  // The post shows at least one face squarely enough from every direction.
  EXPECT_EQ(detected, samples);
  const char* names[3] = {"bearing [deg]", "distance [m]", "orientation [deg]"};
  for (int k = 0; k < 3; ++k) {
    std::vector<double> joint, best;
    pooled(r, k, &joint, &best);
    const double jm = median(joint), j95 = percentile(joint, 95);
    const double bm = median(best), b95 = percentile(best, 95);
    std::printf("  %-18s joint p50 %.6f p95 %.6f | best single tag p50 %.6f p95 %.6f  (n = %zu)\n",
                names[k], jm, j95, bm, b95, joint.size());
    EXPECT_GT(joint.size(), 3000u) << names[k];
    // Where one face is in view the joint PnP is that tag's own optimum: equal up to the
    // solvers' convergence (1e-6 of the unit).
    EXPECT_LE(jm, bm + 1e-6) << names[k];
    EXPECT_LE(j95, b95 + 1e-6) << names[k];
  }
}

/// One render of the post from azimuth `phi_deg` (about +z_W from +x_W, r = 6 m, 1.5 m above).
struct PostView {
  TagDetection d;
  Vec3 p_true;  // L's origin in C
  Quat q_true;  // L -> C
};

PostView viewPost(TagPerception& tp, double phi_deg) {
  const sim::Scenario sc = sim::loadScenario("orbit_post");
  const sim::Landmark& post = sc.landmarks.front();
  std::vector<sim::SceneObject> scene;
  for (std::size_t i = 0; i < post.tags.size(); ++i) {
    const sim::LandmarkPose pose = post.tagPose(i);
    scene.push_back({pose.p_w, pose.q_wl, post.tags[i].id, post.tags[i].size_m, 0.0, 0.0});
  }
  const double phi = phi_deg * M_PI / 180.0;
  Vec3 p_wc;
  Quat q_wc;
  sim::cameraPoseFromBody(post.p_w + Vec3(6.0 * std::cos(phi), 6.0 * std::sin(phi), 1.5),
                          Quat(Eigen::AngleAxisd(phi + M_PI, Vec3::UnitZ())), model::CameraMount(),
                          &p_wc, &q_wc);
  sim::SceneRenderer r;
  const image_t img = r.render(p_wc, q_wc, scene);
  PostView v;
  // Through the wire and back: what the estimator receives.
  v.d = fromMessage(toMessage(tp.process(*frameOf(img), 0)));
  v.p_true = q_wc.conjugate() * (post.p_w - p_wc);
  v.q_true = (q_wc.conjugate() * post.q_wl).normalized();
  return v;
}

TEST(BundlePerception, TwoFacesGiveThePostsCentreAndOrientationAndAreFlagged) {
  TagPerception tp(bundleParams(sim::loadScenario("orbit_post").landmarks.front()));
  const PostView v = viewPost(tp, -135.0);  // faces 20 (-x_W) and 23 (-y_W) at 45°
  ASSERT_TRUE(v.d.detected) << reasonString(v.d.reason);
  EXPECT_EQ(v.d.tag_id, 20);  // the target names the landmark
  EXPECT_EQ(v.d.landmark_tags, 2);
  ASSERT_EQ(v.d.tags.size(), 2u);
  EXPECT_EQ(v.d.tags[0].tag_id, 20);
  EXPECT_EQ(v.d.tags[1].tag_id, 23);
  EXPECT_TRUE(v.d.tags[0].in_landmark);
  EXPECT_TRUE(v.d.tags[1].in_landmark);
  EXPECT_LT((v.d.p_lc_c - v.p_true).norm(), 0.02);
  EXPECT_NEAR(v.d.distance_m, v.p_true.norm(), 0.02);
  EXPECT_LT(v.d.q_ct.angularDistance(v.q_true) * kRadToDeg, 0.5);
  EXPECT_LT((v.d.q_cl * Vec3::UnitZ() - v.d.bearing_c).norm(), 1e-9);
  EXPECT_LT((v.d.bearing_c - v.p_true.normalized()).norm(), 1e-3);
  // Neither face's centre is the landmark's: each is 0.625 m from it.
  for (const TagMeasurement& t : v.d.tags) EXPECT_GT((t.p_lc_c - v.p_true).norm(), 0.5);
}

TEST(BundlePerception, AFaceOtherThanTheTargetsStillMeasuresTheLandmark) {
  const sim::Landmark post = sim::loadScenario("orbit_post").landmarks.front();
  TagPerception bundle(bundleParams(post));
  const PostView v = viewPost(bundle, -90.0);  // face 23 square on, the target's face edge-on
  ASSERT_TRUE(v.d.detected) << reasonString(v.d.reason);
  EXPECT_EQ(v.d.landmark_tags, 1);
  ASSERT_EQ(v.d.tags.size(), 1u);
  EXPECT_EQ(v.d.tags[0].tag_id, 23);
  EXPECT_LT((v.d.p_lc_c - v.p_true).norm(), 0.03);
  EXPECT_LT(v.d.q_ct.angularDistance(v.q_true) * kRadToDeg, 1.0);
  // The same tags without the bundle: the target is out of view.
  PerceptionParams single = bundleParams(post);
  single.bundle_ids.clear();
  single.bundle_poses_l.clear();
  TagPerception one(single);
  const PostView w = viewPost(one, -90.0);
  EXPECT_FALSE(w.d.detected);
  EXPECT_EQ(w.d.reason, TagRejection::kOtherTag);
  EXPECT_EQ(w.d.landmark_tags, 0);
  ASSERT_EQ(w.d.tags.size(), 1u);
  EXPECT_FALSE(w.d.tags[0].in_landmark);
}

}  // namespace
}  // namespace pcvpc::perception
