#include "pcvpc/runner/experiment.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "pcvpc/runner/ibvs_baseline.hpp"
#include "pcvpc/runner/plots.hpp"
#include "pcvpc/runner/report.hpp"
#include "pcvpc/runner/visual_prediction.hpp"
#include "pcvpc/sim/renderer.hpp"

namespace pcvpc::runner {
namespace {

std::string fmtDuration(double s) {
  const int t = static_cast<int>(std::round(std::max(0.0, s)));
  std::ostringstream o;
  if (t >= 60) o << t / 60 << "m";
  o << std::setw(t >= 60 ? 2 : 1) << std::setfill('0') << t % 60 << "s";
  return o.str();
}

double mean(const std::vector<double>& v) { return meanFinite(v); }

void writeSummary(const std::string& dir, const std::string& name, const std::vector<Row>& rows,
                  double wall_s, const std::string& md_title, const std::string& md_notes,
                  const ExperimentOptions& opt, int jobs) {
  std::ofstream j(dir + "/summary.json");
  j << "{\"experiment\": \"" << name << "\", \"wall_time_s\": " << num(wall_s)
    << ", \"jobs\": " << jobs << ", \"seed\": " << opt.seed
    << ", \"quick\": " << (opt.quick ? "true" : "false") << ", \"rows\": [";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    j << (i ? ",\n  " : "\n  ") << "{";
    for (std::size_t k = 0; k < rows[i].fields.size(); ++k) {
      j << (k ? ", " : "") << "\"" << rows[i].fields[k].first << "\": " << rows[i].fields[k].second;
    }
    j << "}";
  }
  j << "\n]}\n";
  std::ofstream m(dir + "/summary.md");
  m << "# " << md_title << "\n\n";
  std::vector<Fields> table;
  for (const auto& r : rows) table.push_back(r.fields);
  writeMarkdownTable(m, table);
  m << "\nWall time " << num(wall_s, 4) << " s on " << jobs << " parallel jobs (seed " << opt.seed
    << ").\n";
  if (!md_notes.empty()) m << "\n" << md_notes << "\n";
}

void writeTrialsCsv(const std::string& path, const std::vector<std::string>& labels,
                    const std::vector<TrialOutcome>& out) {
  std::ofstream f(path);
  f << "trial,label,success,reason,duration_s,time_to_converge_s,average_speed_mps,final_position_"
       "error_m,"
       "tracking_rmse_m,tracking_max_m,max_altitude_change_m,min_plan_fov_margin,min_true_fov_"
       "margin,"
       "tag_lost_total_s,tag_lost_longest_s,frames,detections,solve_p50_ms,solve_p99_ms,solver_"
       "failures,"
       "mean_abs_s,sim_time_s,wall_time_s\n";
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& s = out[i].summary;
    std::string reason = s.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '"', '\'');
    f << i << "," << labels[i] << "," << (s.success ? 1 : 0) << ",\"" << reason << "\","
      << s.duration_s << "," << s.time_to_converge_s << "," << s.average_speed_mps << ","
      << s.final_position_error_m << "," << s.tracking_rmse_m << "," << s.tracking_max_m << ","
      << s.max_altitude_change_m << "," << s.min_plan_fov_margin << "," << s.min_true_fov_margin
      << "," << s.tag_lost_total_s << "," << s.tag_lost_longest_s << "," << s.frames << ","
      << s.detections << "," << s.solve_p50_ms << "," << s.solve_p99_ms << "," << s.solver_failures
      << "," << s.mean_abs_s << "," << out[i].sim_time_s << "," << out[i].wall_time_s << "\n";
  }
}

/// Track of one trial as plot columns: t x y z s_x s_y d yaw_deg err cam_dx cam_dy.
void writeTrack(const std::string& path, const FlightEvaluator& e,
                const model::CameraMount& mount) {
  std::vector<std::vector<double>> rows;
  for (const auto& p : e.track()) {
    const model::Vec3 axis = p.q_wb * (mount.q_bc * model::Vec3::UnitZ());  // optical axis in W
    rows.push_back({p.t_s, p.p_w.x(), p.p_w.y(), p.p_w.z(), p.s_x, p.s_y, p.d,
                    p.yaw_rad * 180.0 / M_PI, p.tracking_error_m, axis.x(), axis.y(),
                    p.has_ref ? p.p_ref_w.x() : NAN, p.has_ref ? p.p_ref_w.y() : NAN,
                    p.has_ref ? p.p_ref_w.z() : NAN});
  }
  writeColumns(path,
               "t_s x_m y_m z_m s_x s_y d_m yaw_deg tracking_error_m cam_axis_x cam_axis_y ref_x "
               "ref_y ref_z",
               rows);
}

/// Every 25th sample of a track, for camera-axis arrows.
void writeArrows(const std::string& path, const FlightEvaluator& e, const model::CameraMount& mount,
                 int every) {
  std::vector<std::vector<double>> rows;
  for (std::size_t i = 0; i < e.track().size(); i += static_cast<std::size_t>(every)) {
    const auto& p = e.track()[i];
    const model::Vec3 axis = p.q_wb * (mount.q_bc * model::Vec3::UnitZ());
    const model::Vec3 right = p.q_wb * (mount.q_bc * model::Vec3::UnitX());
    rows.push_back(
        {p.p_w.x(), p.p_w.y(), 0.8 * axis.x(), 0.8 * axis.y(), 0.5 * right.x(), 0.5 * right.y()});
  }
  writeColumns(path, "x_m y_m zc_dx zc_dy xc_dx xc_dy", rows);
}

const char* kHead = "set terminal pngcairo size 1000,760 font 'Sans,11'\nset grid\n";

std::string gateLine(const model::Vec3& landmark) {
  std::ostringstream o;
  o << "set arrow from " << landmark.x() << "," << landmark.y() - 1.0 << " to " << landmark.x()
    << "," << landmark.y() + 1.0 << " nohead lw 4 lc rgb 'black'\n";
  return o.str();
}

// ------------------------------------------------------------------------------------------------
int gateReach(const ExperimentOptions& opt, int jobs) {
  const int trials = opt.trials > 0 ? opt.trials : 1;
  std::vector<TrialConfig> cfgs;
  std::vector<std::string> labels;
  for (int start = 1; start <= 5; ++start) {
    for (int k = 0; k < trials; ++k) {
      TrialConfig c;
      c.stack = opt.stack;
      c.mission =
          makeMission("gate_reach_" + std::to_string(start), 0, 1, c.stack.controller.camera_mount);
      if (opt.quick) c.mission.scenario.duration_s = 6.0;
      c.seed = opt.seed + static_cast<std::uint64_t>(k);
      cfgs.push_back(c);
      labels.push_back("start" + std::to_string(start));
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = runTrials(cfgs, jobs, "gate-reach");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = opt.out_dir;
  writeTrialsCsv(dir + "/trials.csv", labels, out);

  std::vector<Row> rows;
  int total_ok = 0;
  std::vector<double> all_speeds;
  for (int start = 1; start <= 5; ++start) {
    int ok = 0;
    std::vector<double> ttc, spd, fin;
    for (int k = 0; k < trials; ++k) {
      const auto& s = out[static_cast<std::size_t>((start - 1) * trials + k)].summary;
      ok += s.success;
      if (s.time_to_converge_s >= 0) ttc.push_back(s.time_to_converge_s);
      if (s.average_speed_mps > 0) {
        spd.push_back(s.average_speed_mps);
        all_speeds.push_back(s.average_speed_mps);
      }
      fin.push_back(s.final_position_error_m);
    }
    total_ok += ok;
    const auto& sc = cfgs[static_cast<std::size_t>((start - 1) * trials)].mission.scenario;
    std::ostringstream pos;
    pos << "(" << sc.initial.p_w.x() << ", " << sc.initial.p_w.y() << ", " << sc.initial.p_w.z()
        << ")";
    rows.push_back(Row()
                       .set("start", start)
                       .set("position_m", pos.str())
                       .set("heading_deg", std::round(model::yawOf(sc.initial.q_wb) * 180.0 / M_PI))
                       .set("trials", trials)
                       .set("successes", ok)
                       .set("time_to_converge_s", mean(ttc))
                       .set("average_speed_mps", mean(spd))
                       .set("final_position_error_m", mean(fin)));
  }
  writeSummary(
      dir, "gate-reach", rows, wall, "Gate reaching from the five Table I starts",
      "Average speed over all converged flights: " + num(mean(all_speeds), 3) +
          " m/s (paper: 2.4 m/s). Success: tag detected in every frame, within 0.3 m and 0.3 m/s "
          "of the goal within 15 s (DESIGN §7).",
      opt, jobs);

  // Paths (top view) and initial images.
  const auto& mount = opt.stack.controller.camera_mount;
  std::string plot = std::string(kHead) + "set output '" + dir +
                     "/paths.png'\nset title 'Gate reaching: paths (top view)'\n" +
                     "set xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n" +
                     gateLine(cfgs[0].mission.scenario.landmark.p_w) + "plot ";
  for (int start = 1; start <= 5; ++start) {
    const auto& o = out[static_cast<std::size_t>((start - 1) * trials)];
    const std::string f = dir + "/track_start" + std::to_string(start) + ".dat";
    writeTrack(f, *o.evaluator, mount);
    plot += std::string(start > 1 ? ", " : "") + "'" + f + "' u 2:3 w l lw 2 t 'start " +
            std::to_string(start) + (o.summary.success ? "" : " (failed)") + "'";
  }
  const auto& g = cfgs[0].mission.eval.goal_p_w;
  plot += ", '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'\n" + std::to_string(g.x()) + " " +
          std::to_string(g.y()) + "\ne\n";
  runGnuplot(dir + "/paths.gp", plot);
  sim::SceneRenderer renderer(opt.stack.sim.camera, opt.stack.sim.render);
  for (int start = 0; start <= 5; ++start) {
    const auto& sc =
        cfgs[static_cast<std::size_t>(std::max(0, start - 1) * trials)].mission.scenario;
    model::Vec3 p_wb = start == 0 ? cfgs[0].mission.eval.goal_p_w : sc.initial.p_w;
    model::Quat q_wb = start == 0 ? model::Quat::Identity() : sc.initial.q_wb;
    model::Vec3 p_wc;
    model::Quat q_wc;
    sim::cameraPoseFromBody(p_wb, q_wb, mount, &p_wc, &q_wc);
    const image_t img = renderer.render(p_wc, q_wc, sc.landmark.p_w, sc.landmark.q_wl);
    cv::Mat m(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data.data()),
              static_cast<std::size_t>(img.stride));
    cv::imwrite(dir + (start == 0 ? std::string("/reference_image.png")
                                  : "/initial_image_" + std::to_string(start) + ".png"),
                m);
  }
  return total_ok == 5 * trials ? 0 : 1;
}

// ------------------------------------------------------------------------------------------------
int quarterCircle(const ExperimentOptions& opt, int jobs) {
  std::vector<double> speeds = opt.speeds;
  if (speeds.empty())
    speeds = opt.quick ? std::vector<double>{1.0, 9.0}
                       : std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const int trials = opt.trials > 0 ? opt.trials : 1;
  std::vector<TrialConfig> cfgs;
  std::vector<std::string> labels;
  for (double v : speeds) {
    for (int k = 0; k < trials; ++k) {
      TrialConfig c;
      c.stack = opt.stack;
      c.mission = makeMission("quarter_circle", v, 1, c.stack.controller.camera_mount);
      c.seed = opt.seed + static_cast<std::uint64_t>(k);
      cfgs.push_back(c);
      labels.push_back("v" + num(v));
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = runTrials(cfgs, jobs, "quarter-circle");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = opt.out_dir;
  writeTrialsCsv(dir + "/trials.csv", labels, out);
  std::vector<Row> rows;
  bool ok_1_9 = true;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    int ok = 0;
    std::vector<double> rmse, dz, margin, lost;
    for (int k = 0; k < trials; ++k) {
      const auto& s =
          out[i * static_cast<std::size_t>(trials) + static_cast<std::size_t>(k)].summary;
      ok += s.success;
      rmse.push_back(s.tracking_rmse_m);
      dz.push_back(s.max_altitude_change_m);
      margin.push_back(s.min_true_fov_margin);
      lost.push_back(s.tag_lost_longest_s);
    }
    if (speeds[i] <= 9.0 && ok < trials) ok_1_9 = false;
    rows.push_back(Row()
                       .set("speed_mps", speeds[i])
                       .set("trials", trials)
                       .set("successes", ok)
                       .set("tracking_rmse_m", mean(rmse))
                       .set("max_altitude_change_m", mean(dz))
                       .set("min_fov_margin", mean(margin))
                       .set("tag_lost_longest_s", mean(lost)));
  }
  const ImageBounds image = ImageBounds::of(opt.stack.sim.camera, opt.stack.controller.ocp);
  writeSummary(
      dir, "quarter-circle", rows, wall, "Quarter circle (r = 8 m about the landmark, ±45°)",
      "Paper: succeeds up to 9 m/s; max altitude change 1.072 m at 9 m/s. min_fov_margin is the "
      "smallest distance of the true feature to the image edge in normalised coordinates (edge at "
      "|s_x| = " +
          num(image.edge_max.x(), 3) + ", |s_y| = " + num(image.edge_max.y(), 3) + ").",
      opt, jobs);
  const auto& mount = opt.stack.controller.camera_mount;
  std::string alt = std::string(kHead) + "set output '" + dir +
                    "/altitude.png'\nset title 'Quarter circle: altitude'\n"
                    "set xlabel 'time [s]'\nset ylabel 'z_W [m]'\nplot ";
  int n = 0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    if (!(speeds[i] == 1.0 || speeds[i] == 9.0 || speeds.size() <= 2)) continue;
    const auto& o = out[i * static_cast<std::size_t>(trials)];
    const model::Vec3 tc_landmark =
        cfgs[i * static_cast<std::size_t>(trials)].mission.scenario.landmark.p_w;
    const std::string tag = "v" + num(speeds[i]);
    writeTrack(dir + "/track_" + tag + ".dat", *o.evaluator, mount);
    writeArrows(dir + "/axes_" + tag + ".dat", *o.evaluator, mount, 20);
    runGnuplot(
        dir + "/path_" + tag + ".gp",
        std::string(kHead) + "set output '" + dir + "/path_" + tag +
            ".png'\nset title 'Quarter circle at " + num(speeds[i]) +
            " m/s: path and camera axes (blue z_c, red x_c)'\nset xlabel 'x_W [m]'\n"
            "set ylabel 'y_W [m]'\nset size ratio -1\nset xrange [-3:7]\nset yrange [-7:7]\n" +
            gateLine(tc_landmark) + "plot '" + dir + "/track_" + tag +
            ".dat' u 12:13 w l dt 2 lc rgb 'gray40' t 'reference', '" + dir + "/track_" + tag +
            ".dat' u 2:3 w l lw 2 lc rgb 'black' t 'flown', '" + dir + "/axes_" + tag +
            ".dat' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c', '' u 1:2:5:6 w vectors lc rgb 'red' "
            "t 'x_c'\n");
    alt += std::string(n++ ? ", " : "") + "'" + dir + "/track_" + tag + ".dat' u 1:4 w l lw 2 t '" +
           num(speeds[i]) + " m/s'";
  }
  alt += "\n";
  runGnuplot(dir + "/altitude.gp", alt);
  return ok_1_9 ? 0 : 1;
}

// ------------------------------------------------------------------------------------------------
int successRate(const ExperimentOptions& opt, int jobs) {
  std::vector<double> speeds = opt.speeds;
  if (speeds.empty())
    speeds = opt.quick ? std::vector<double>{8.0} : std::vector<double>{6, 7, 8, 9, 10};
  const int trials = opt.trials > 0 ? opt.trials : 20;
  const int passes = opt.quick ? 1 : 3;
  const std::map<double, std::pair<int, int>> paper = {{6, {100, 100}},
                                                       {7, {100, 100}},
                                                       {8, {80, 100}},
                                                       {9, {0, 85}},
                                                       {10, {0, 0}}};  // (without, with) [%]
  std::vector<TrialConfig> cfgs;
  std::vector<std::string> labels;
  for (double v : speeds) {
    for (int perception = 1; perception >= 0; --perception) {
      for (int k = 0; k < trials; ++k) {
        TrialConfig c;
        c.stack = opt.stack;
        c.stack.controller.ocp.perception_objective = perception == 1;
        c.mission = makeMission("quarter_circle", v, passes, c.stack.controller.camera_mount);
        // Randomised trial: start pose, sensor noise (seed) and latencies.
        const std::uint64_t seed = opt.seed + static_cast<std::uint64_t>(k) * 7919u +
                                   static_cast<std::uint64_t>(std::llround(v * 100));
        std::mt19937_64 rng(seed);
        std::normal_distribution<double> n01(0.0, 1.0);
        std::uniform_real_distribution<double> u01(0.0, 1.0);
        auto& init = c.mission.scenario.initial;
        init.p_w += model::Vec3(0.15 * n01(rng), 0.15 * n01(rng), 0.1 * n01(rng));
        init.q_wb =
            model::fromEulerZyx(0.0, 0.0, model::yawOf(init.q_wb) + 3.0 * M_PI / 180.0 * n01(rng));
        c.stack.lockstep.latency.perception_us = static_cast<std::int64_t>(5000 + 10000 * u01(rng));
        c.stack.lockstep.latency.controller_us = static_cast<std::int64_t>(2000 + 6000 * u01(rng));
        c.seed = seed;
        cfgs.push_back(c);
        labels.push_back("v" + num(v) + (perception ? "_with" : "_without"));
      }
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = runTrials(cfgs, jobs, "success-rate");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = opt.out_dir;
  writeTrialsCsv(dir + "/trials.csv", labels, out);
  std::vector<Row> rows;
  bool beats = true;
  std::size_t idx = 0;
  for (double v : speeds) {
    for (int perception = 1; perception >= 0; --perception) {
      int ok = 0;
      for (int k = 0; k < trials; ++k) ok += out[idx + static_cast<std::size_t>(k)].summary.success;
      const auto it = paper.find(v);
      const int paper_rate =
          it == paper.end() ? -1 : (perception ? it->second.second : it->second.first);
      const double rate = 100.0 * ok / trials;
      if (perception && paper_rate >= 0 && rate < paper_rate) beats = false;
      rows.push_back(
          Row()
              .set("speed_mps", v)
              .set("perception", perception == 1)
              .set("trials", trials)
              .set("successes", ok)
              .set("success_rate_percent", rate)
              .raw("paper_percent", paper_rate >= 0 ? std::to_string(paper_rate) : "null"));
      // Image-space feature distribution of every trial of this row.
      std::vector<std::vector<double>> feat;
      for (int k = 0; k < trials; ++k) {
        for (const auto& f : out[idx + static_cast<std::size_t>(k)].evaluator->features())
          feat.push_back({f.s_x, f.s_y, f.d});
      }
      const std::string tag = "v" + num(v) + (perception ? "_with" : "_without");
      writeColumns(dir + "/features_" + tag + ".dat", "s_x s_y d_m", feat);
      runGnuplot(dir + "/features_" + tag + ".gp",
                 std::string(kHead) + "set output '" + dir + "/features_" + tag +
                     ".png'\nset title 'Feature in the image, " + num(v) + " m/s, " +
                     (perception ? "with" : "without") + " perception objective (" +
                     std::to_string(ok) + "/" + std::to_string(trials) + " succeeded)'\n" +
                     imageFrameGnuplot(out[idx].evaluator->spec().image) +
                     "set cblabel 'distance [m]'\nset palette rgb 33,13,10\n"
                     "plot '" +
                     dir + "/features_" + tag +
                     ".dat' u 1:2:3 w p pt 7 ps 0.3 lc palette notitle\n");
      idx += static_cast<std::size_t>(trials);
    }
  }
  writeSummary(
      dir, "success-rate", rows, wall,
      "Success rate with and without the perception objective (Table II)",
      "A trial is " + std::to_string(passes) +
          " consecutive passes of the quarter circle with a randomised start (σ 0.15 m, 3° yaw), "
          "sensor noise seed and latencies (perception 5–15 ms, controller 2–8 ms). It fails if "
          "the "
          "tag is lost for more than 0.2 s or leaves the image, the tracking error exceeds 1.5 m, "
          "the "
          "vehicle drops below 0.3 m, or the controller fails (DESIGN §7). paper_percent: Table "
          "II.",
      opt, jobs);
  return beats ? 0 : 1;
}

// ------------------------------------------------------------------------------------------------
int circleFixedHeading(const ExperimentOptions& opt, int jobs) {
  TrialConfig c;
  c.stack = opt.stack;
  const double v = opt.speeds.empty() ? 2.0 : opt.speeds.front();
  c.mission = makeMission("circle_fixed_heading", v, 1, c.stack.controller.camera_mount);
  c.seed = opt.seed;
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = runTrials({c}, jobs, "circle-fixed-heading");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string dir = opt.out_dir;
  writeTrialsCsv(dir + "/trials.csv", {"circle"}, out);
  const auto& e = *out[0].evaluator;
  double max_yaw = 0;
  for (const auto& p : e.track()) max_yaw = std::max(max_yaw, std::abs(p.yaw_rad));
  const auto& s = out[0].summary;
  writeSummary(
      dir, "circle-fixed-heading",
      {Row()
           .set("speed_mps", v)
           .set("trials", 1)
           .set("successes", s.success ? 1 : 0)
           .set("max_heading_deg", max_yaw * 180.0 / M_PI)
           .set("tracking_rmse_m", s.tracking_rmse_m)
           .set("min_fov_margin", s.min_true_fov_margin)},
      wall, "Circle with a fixed heading reference (Fig. 5)",
      "Reference heading 0 throughout; the controller turns towards the gate to keep it in view.",
      opt, jobs);
  const auto& mount = opt.stack.controller.camera_mount;
  writeTrack(dir + "/track.dat", e, mount);
  writeArrows(dir + "/axes.dat", e, mount, 25);
  runGnuplot(dir + "/heading.gp",
             std::string(kHead) + "set output '" + dir +
                 "/heading.png'\n"
                 "set title 'Circle with heading reference 0: heading the controller chose'\n"
                 "set xlabel 'time [s]'\nset ylabel 'heading [deg]'\n"
                 "plot '" +
                 dir + "/track.dat' u 1:8 w l lw 2 t 'flown heading', 0 dt 2 t 'reference'\n");
  runGnuplot(dir + "/path.gp",
             std::string(kHead) + "set output '" + dir +
                 "/path.png'\nset title 'Circle: path and camera axes'\n"
                 "set xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n" +
                 gateLine(model::Vec3(6, 0, 3)) + "plot '" + dir +
                 "/track.dat' u 12:13 w l dt 2 t 'reference', '' u 2:3 w l lw 2 t 'flown', '" +
                 dir + "/axes.dat' u 1:2:3:4 w vectors lc rgb 'blue' t 'z_c'\n");
  runGnuplot(dir + "/image.gp", std::string(kHead) + "set output '" + dir +
                                    "/image.png'\nset title 'Feature track in the image'\n" +
                                    imageFrameGnuplot(e.spec().image) +
                                    "set cblabel 'time [s]'\nplot '" + dir +
                                    "/track.dat' u 5:6:1 w p pt 7 ps 0.4 lc palette notitle\n");
  return s.success ? 0 : 1;
}

}  // namespace

std::vector<TrialOutcome> runTrials(const std::vector<TrialConfig>& configs, int jobs,
                                    const std::string& label) {
  std::vector<TrialOutcome> out(configs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0}, failed{0};
  std::mutex mu;
  const bool tty = isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](bool final) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int d = done.load();
    const int n = static_cast<int>(configs.size());
    const double eta = d > 0 ? el / d * (n - d) : 0.0;
    std::ostringstream o;
    if (tty) {
      const int width = 30, fill = n > 0 ? width * d / n : width;
      o << "\r" << label << " [" << std::string(static_cast<std::size_t>(fill), '#')
        << std::string(static_cast<std::size_t>(width - fill), '.') << "] " << d << "/" << n
        << " failed " << failed.load() << "  elapsed " << fmtDuration(el) << "  ETA "
        << fmtDuration(eta) << "   ";
      if (final) o << "\n";
    } else {
      o << label << ": " << d << "/" << n << " trials done, " << failed.load()
        << " failed, elapsed " << fmtDuration(el) << ", ETA " << fmtDuration(eta) << "\n";
    }
    std::cerr << o.str() << std::flush;
  };
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= configs.size()) return;
      TrialOutcome r;
      try {
        r = runTrial(configs[i]);
      } catch (const std::exception& e) {
        r.summary.success = false;
        r.summary.reason = std::string("trial threw: ") + e.what();
        r.evaluator = std::make_shared<FlightEvaluator>(configs[i].mission.eval);
      }
      std::lock_guard<std::mutex> lock(mu);
      out[i] = std::move(r);
      if (!out[i].summary.success) ++failed;
      ++done;
      report(false);
    }
  };
  const int n_threads = std::max(1, std::min<int>(jobs, static_cast<int>(configs.size())));
  std::vector<std::thread> pool;
  for (int t = 0; t < n_threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (tty) report(true);
  return out;
}

std::vector<std::string> experimentNames() {
  return {"gate-reach",           "quarter-circle",    "success-rate",
          "circle-fixed-heading", "visual-prediction", "ibvs-baseline"};
}

int runExperiment(const std::string& name, const ExperimentOptions& options) {
  const int jobs = options.jobs > 0
                       ? options.jobs
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::filesystem::create_directories(options.out_dir);
  if (name == "gate-reach") return gateReach(options, jobs);
  if (name == "quarter-circle") return quarterCircle(options, jobs);
  if (name == "success-rate") return successRate(options, jobs);
  if (name == "circle-fixed-heading") return circleFixedHeading(options, jobs);
  if (name == "visual-prediction") return visualPredictionExperiment(options, jobs);
  if (name == "ibvs-baseline") return ibvsBaselineExperiment(options, jobs);
  std::cerr << "unknown or not yet available experiment '" << name << "'" << std::endl;
  return 2;
}

}  // namespace pcvpc::runner
