#include "pcvpc/experiments/outputs.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "pcvpc/evaluation/plots.hpp"

namespace pcvpc::experiments {

using evaluation::Fields;
using evaluation::FlightEvaluator;
using evaluation::num;
using evaluation::Row;
using evaluation::writeColumns;
using evaluation::writeMarkdownTable;

OutputDirs OutputDirs::of(const ExperimentOptions& options) {
  namespace fs = std::filesystem;
  OutputDirs d;
  d.out = fs::absolute(options.out_dir).lexically_normal().string();
  d.data = options.data_dir.empty() ? d.out + "/data"
                                    : fs::absolute(options.data_dir).lexically_normal().string();
  while (d.out.size() > 1 && d.out.back() == '/') d.out.pop_back();
  while (d.data.size() > 1 && d.data.back() == '/') d.data.pop_back();
  fs::create_directories(d.out);
  fs::create_directories(d.data);
  return d;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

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

std::string csvCell(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "n/a";
  std::ostringstream o;
  o << *v;
  return o.str();
}

void writeTrialsCsv(const std::string& path, const std::vector<std::string>& labels,
                    const std::vector<runner::TrialOutcome>& out) {
  std::ofstream f(path);
  f << "trial,label,success,reason,duration_s,time_to_converge_s,average_speed_mps,final_position_"
       "error_m,"
       "tracking_rmse_m,tracking_max_m,max_altitude_change_m,min_plan_fov_margin,min_true_fov_"
       "margin,"
       "tag_lost_total_s,tag_lost_longest_s,frames,detections,solve_p50_ms,solve_p99_ms,solver_"
       "failures,"
       "mean_abs_s,max_true_fov_violation,max_tilt_deg,sim_time_s,wall_time_s\n";
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& s = out[i].summary;
    std::string reason = s.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '"', '\'');
    f << i << "," << labels[i] << "," << (s.success ? 1 : 0) << ",\"" << reason << "\","
      << s.duration_s << "," << csvCell(s.time_to_converge_s) << "," << csvCell(s.average_speed_mps)
      << "," << csvCell(s.final_position_error_m) << "," << csvCell(s.tracking_rmse_m) << ","
      << csvCell(s.tracking_max_m) << "," << csvCell(s.max_altitude_change_m) << ","
      << csvCell(s.min_plan_fov_margin) << "," << csvCell(s.min_true_fov_margin) << ","
      << csvCell(s.tag_lost_total_s) << "," << csvCell(s.tag_lost_longest_s) << "," << s.frames
      << "," << s.detections << "," << csvCell(s.solve_p50_ms) << "," << csvCell(s.solve_p99_ms)
      << "," << s.solver_failures << "," << csvCell(s.mean_abs_s) << ","
      << csvCell(s.max_true_fov_violation) << "," << csvCell(s.max_tilt_deg) << ","
      << out[i].sim_time_s << "," << out[i].wall_time_s << "\n";
  }
}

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

std::string gateLine(const model::Vec3& landmark_p_w) {
  std::ostringstream o;
  o << "set arrow from " << landmark_p_w.x() << "," << landmark_p_w.y() - 1.0 << " to "
    << landmark_p_w.x() << "," << landmark_p_w.y() + 1.0 << " nohead lw 4 lc rgb 'black'\n";
  return o.str();
}

}  // namespace pcvpc::experiments
