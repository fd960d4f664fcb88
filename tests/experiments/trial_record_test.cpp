// Trial records (what a campaign shard stores for the merge): every field of a flown trial comes
// back bit for bit — the FlightSummary (checked against its own toJson, which lists every field;
// undefined values stay undefined), the outcome's counters and touchdown, each track point and
// detection, the kept rows, NaN and -0.0 included — and a record that is truncated, over-long, of
// another byte order or not a record at all is refused with the source named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "pcvpc/experiments/trial_record.hpp"
#include "pcvpc/params/params.hpp"

namespace pcvpc::experiments {
namespace {

using evaluation::EvaluationSpec;
using evaluation::FlightEvaluator;
using evaluation::FlightSummary;
using evaluation::GateCrossing;
using evaluation::MissionKind;
using evaluation::TrackPoint;

/// The bits of a double (NaN == NaN, -0.0 != 0.0).
std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// A flown trial with a distinct value in every field.
runner::TrialOutcome sampleOutcome() {
  runner::TrialOutcome o;
  FlightSummary& s = o.summary;
  s.scenario = "quarter_circle \"8 m/s\"\nsecond line";
  s.kind = MissionKind::kGateCourse;
  s.success = true;
  s.reason = "";
  s.duration_s = 0.125;
  double v = 0.3;
  for (std::optional<double>* f :
       {&s.tracking_rmse_m, &s.tracking_max_m, &s.course_time_s, &s.blind_s_max,
        &s.max_altitude_change_m, &s.min_plan_fov_margin, &s.min_true_fov_margin,
        &s.max_true_fov_violation, &s.tag_lost_total_s, &s.tag_lost_longest_s,
        &s.judged_tag_lost_longest_s, &s.solve_p50_ms, &s.solve_p99_ms, &s.solve_max_ms,
        &s.max_tilt_deg, &s.mean_abs_s}) {
    *f = v;
    v = v * 1.7 + 1.0 / 3.0;
  }
  // A gate course defines no convergence: those stay undefined, and must come back so.
  s.time_to_converge_s.reset();
  s.average_speed_mps.reset();
  s.final_position_error_m.reset();
  s.min_plan_fov_margin = -0.0;
  s.gates = 3;
  s.gates_inside = 2;
  s.crossings = {GateCrossing{1.25, model::Vec2(0.1, -0.2), true, 0.55},
                 GateCrossing{2.5, model::Vec2(-0.9, 0.0), false, -0.15}};
  s.frames = 601;
  s.detections = 598;
  s.solver_failures = 3;
  s.failsafe_commands = 17;
  s.sim_state = "failed";
  s.sim_reason = "touchdown too fast";
  o.sim_time_s = 12.345678901234567;
  o.wall_time_s = 2.5;
  o.controller_solves = 12345678901LL;
  o.restarts = 2;
  o.flood_messages = 800;
  o.touchdown = runner::Touchdown{11.5, 1.25, 7.5, true};
  std::vector<TrackPoint> track(3);
  for (std::size_t i = 0; i < track.size(); ++i) {
    TrackPoint& p = track[i];
    const double k = static_cast<double>(i) + 0.1;
    p.t_s = 0.002 * k;
    p.p_w = model::Vec3(1 * k, 2 * k, 3 * k);
    p.v_w = model::Vec3(-k, k / 7, std::sqrt(k));
    p.q_wb = model::Quat(0.5, -0.5, 0.5, -0.5 + 1e-17 * k);
    p.yaw_rad = -k;
    p.s_x = 0.1 * k;
    p.s_y = -0.2 * k;
    p.d = 8.0 / k;
    p.in_view = i != 1;
    p.has_ref = i == 2;
    p.p_ref_w = i == 2 ? model::Vec3(6, 0, 3) : model::Vec3::Constant(NAN);
    p.tracking_error_m = i == 2 ? 0.3 : NAN;
    p.mission_time_s = i == 0 ? std::numeric_limits<double>::quiet_NaN() : k;
  }
  std::vector<FlightEvaluator::FeaturePoint> features = {{0.033, 0.01, -0.02, 7.9},
                                                         {0.066, 0.015, -0.025, 7.8}};
  o.evaluator = FlightEvaluator::restored(EvaluationSpec(), track, features);
  return o;
}

const KeptData kKept = {{1.5, NAN, -0.0}, {}, {1e300}};

TEST(TrialRecord, EveryFieldComesBackBitForBit) {
  const runner::TrialOutcome o = sampleOutcome();
  const std::string bytes = trialRecordBytes("0123456789abcdef", 42, o, kKept);
  const TrialRecord r = readTrialRecord(bytes, "test");
  EXPECT_EQ(r.fingerprint, "0123456789abcdef");
  EXPECT_EQ(r.index, 42u);
  const FlightSummary& got = r.outcome.summary;
  EXPECT_EQ(got.toJson(), o.summary.toJson());
  EXPECT_EQ(got.kind, MissionKind::kGateCourse);
  ASSERT_TRUE(got.min_plan_fov_margin.has_value());
  EXPECT_EQ(bits(*got.min_plan_fov_margin), bits(-0.0));
  EXPECT_EQ(bits(got.solve_max_ms.value_or(NAN)), bits(*o.summary.solve_max_ms));
  EXPECT_FALSE(got.time_to_converge_s.has_value());
  EXPECT_FALSE(got.final_position_error_m.has_value());
  EXPECT_EQ(got.gates, 3);
  EXPECT_EQ(got.gates_inside, 2);
  ASSERT_EQ(got.crossings.size(), 2u);
  EXPECT_EQ(bits(got.crossings[1].margin_m), bits(-0.15));
  EXPECT_EQ(got.crossings[1].at_l, model::Vec2(-0.9, 0.0));
  EXPECT_FALSE(got.crossings[1].inside);
  EXPECT_TRUE(got.crossings[0].inside);
  EXPECT_EQ(bits(r.outcome.sim_time_s), bits(o.sim_time_s));
  EXPECT_EQ(r.outcome.controller_solves, o.controller_solves);
  EXPECT_EQ(r.outcome.restarts, 2);
  EXPECT_EQ(r.outcome.flood_messages, 800);
  ASSERT_TRUE(r.outcome.touchdown.has_value());
  EXPECT_EQ(r.outcome.touchdown->speed_mps, 1.25);
  EXPECT_TRUE(r.outcome.touchdown->crash);
  EXPECT_FALSE(r.outcome.evaluator);  // the merge restores it with the campaign's spec

  const auto& want = o.evaluator->track();
  ASSERT_EQ(r.track.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    const TrackPoint &a = r.track[i], &b = want[i];
    for (auto [x, y] : {std::pair{a.t_s, b.t_s},
                        {a.yaw_rad, b.yaw_rad},
                        {a.s_x, b.s_x},
                        {a.s_y, b.s_y},
                        {a.d, b.d},
                        {a.tracking_error_m, b.tracking_error_m},
                        {a.mission_time_s, b.mission_time_s},
                        {a.q_wb.w(), b.q_wb.w()},
                        {a.q_wb.z(), b.q_wb.z()}}) {
      EXPECT_EQ(bits(x), bits(y)) << "track point " << i;
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(bits(a.p_w[k]), bits(b.p_w[k]));
      EXPECT_EQ(bits(a.v_w[k]), bits(b.v_w[k]));
      EXPECT_EQ(bits(a.p_ref_w[k]), bits(b.p_ref_w[k]));
    }
    EXPECT_EQ(a.in_view, b.in_view);
    EXPECT_EQ(a.has_ref, b.has_ref);
  }
  ASSERT_EQ(r.features.size(), 2u);
  EXPECT_EQ(r.features[1].d, 7.8);
  ASSERT_EQ(r.kept.size(), kKept.size());
  EXPECT_TRUE(std::isnan(r.kept[0][1]));
  EXPECT_EQ(bits(r.kept[0][2]), bits(-0.0));
  EXPECT_TRUE(r.kept[1].empty());
  EXPECT_EQ(r.kept[2][0], 1e300);

  // Written again from what was read: the same bytes.
  runner::TrialOutcome again = r.outcome;
  again.evaluator = FlightEvaluator::restored(EvaluationSpec(), r.track, r.features);
  EXPECT_EQ(trialRecordBytes(r.fingerprint, r.index, again, r.kept), bytes);
  // The head alone needs only the first bytes.
  const TrialRecord h = readTrialRecordHead(bytes.substr(0, 128), "head");
  EXPECT_EQ(h.index, 42u);
  EXPECT_EQ(h.fingerprint, "0123456789abcdef");
}

/// The message of the ConfigError `bytes` raise, or "" when they are read.
std::string refusal(const std::string& bytes) {
  try {
    readTrialRecord(bytes, "shard_1/trials/000042.trial");
  } catch (const params::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TrialRecord, BrokenRecordsAreRefusedNamingTheFile) {
  const std::string bytes = trialRecordBytes("fp", 42, sampleOutcome(), kKept);
  ASSERT_EQ(refusal(bytes), "");
  for (std::size_t cut : {bytes.size() - 1, bytes.size() / 2, std::size_t{3}}) {
    const std::string why = refusal(bytes.substr(0, cut));
    EXPECT_NE(why.find("shard_1/trials/000042.trial"), std::string::npos) << why;
  }
  EXPECT_NE(refusal(bytes + "x").find("bytes after the record"), std::string::npos);
  EXPECT_NE(refusal("a trials.csv line\n").find("not a readable trial record"), std::string::npos);
  // The byte-order mark follows the magic (length + 18 characters) and the version.
  std::string swapped = bytes;
  const std::size_t mark = 8 + 18 + 4;
  std::swap(swapped[mark], swapped[mark + 3]);
  std::swap(swapped[mark + 1], swapped[mark + 2]);
  EXPECT_NE(refusal(swapped).find("other byte order"), std::string::npos) << refusal(swapped);
  // A length field that claims more than the file holds is refused before allocating.
  std::string huge = bytes;
  const std::size_t fp_len = mark + 4;
  for (int k = 0; k < 8; ++k) huge[fp_len + static_cast<std::size_t>(k)] = '\x7f';
  EXPECT_NE(refusal(huge).find("length beyond the end"), std::string::npos) << refusal(huge);
}

}  // namespace
}  // namespace pcvpc::experiments
