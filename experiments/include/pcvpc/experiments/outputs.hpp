#pragma once
/// @file
/// Outputs shared by the experiments: where files go, summary.json / summary.md, the per-trial
/// CSV, flight tracks as plot columns and the gnuplot pieces every figure uses.

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/evaluation/report.hpp"
#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/model/camera.hpp"

namespace pcvpc::experiments {

/// Absolute output paths of one run (gnuplot scripts then work from any directory).
struct OutputDirs {
  std::string out;   ///< summaries and PNG figures
  std::string data;  ///< data files and gnuplot scripts
  /// From the options (data_dir empty: `<out_dir>/data`); both directories are created.
  static OutputDirs of(const ExperimentOptions& options);
  std::string figure(const std::string& file) const { return out + "/" + file; }
  std::string datum(const std::string& file) const { return data + "/" + file; }
};

/// Wall time since `t0` [s].
double secondsSince(std::chrono::steady_clock::time_point t0);

/// summary.json ({experiment, wall_time_s, jobs, seed, quick, rows}) and summary.md (title, table
/// of the rows, wall time, notes) in `dir`.
void writeSummary(const std::string& dir, const std::string& name,
                  const std::vector<evaluation::Row>& rows, double wall_s,
                  const std::string& md_title, const std::string& md_notes,
                  const ExperimentOptions& opt, int jobs);

/// A CSV cell of a value the flight may not define: 6 significant digits, or n/a.
std::string csvCell(const std::optional<double>& v);

/// One CSV line per trial with its label and every FlightSummary field (n/a where the flight does
/// not define it).
void writeTrialsCsv(const std::string& path, const std::vector<std::string>& labels,
                    const std::vector<runner::TrialOutcome>& out);

/// Track of one trial as plot columns: t x y z s_x s_y d yaw_deg err cam_dx cam_dy ref_x ref_y
/// ref_z.
void writeTrack(const std::string& path, const evaluation::FlightEvaluator& e,
                const model::CameraMount& mount);

/// Every `every`-th sample of a track, for camera-axis arrows (z_c and x_c in the x-y plane).
void writeArrows(const std::string& path, const evaluation::FlightEvaluator& e,
                 const model::CameraMount& mount, int every);

/// First lines of every figure: PNG terminal and grid.
inline constexpr const char* kGnuplotHead =
    "set terminal pngcairo size 1000,760 font 'Sans,11'\nset grid\n";

/// gnuplot arrow drawing the gate (2 m wide, along y) at the landmark, top view.
std::string gateLine(const model::Vec3& landmark_p_w);

}  // namespace pcvpc::experiments
