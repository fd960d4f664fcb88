#pragma once
/// @file
/// PNG plots with gnuplot (Debian gnuplot-nox, pngcairo): data as whitespace-separated columns,
/// a script per figure, `gnuplot script.gp`. Axes carry units.

#include <string>
#include <vector>

#include "pcvpc/evaluation/evaluator.hpp"
#include "pcvpc/model/quaternion.hpp"

namespace pcvpc::evaluation {

/// gnuplot lines for an image-plane figure: axis labels and ranges (s_y down), the image edge as a
/// black rectangle and the FOV constraint as a red dashed one.
std::string imageFrameGnuplot(const ImageBounds& b);

/// Writes rows of numbers (one row per line, space separated) with a '#' header line.
void writeColumns(const std::string& path, const std::string& header,
                  const std::vector<std::vector<double>>& rows);

/// Runs gnuplot on `script` (written to `script_path`); returns false (with a message on stderr)
/// when gnuplot is missing or fails.
bool runGnuplot(const std::string& script_path, const std::string& script);

/// The three flight figures next to a log: path.png (top view with the landmark and the reference),
/// altitude.png, image.png (true feature track in the image, coloured by distance, with the image
/// edge and FOV constraint the evaluator was given). Returns the number of figures written.
int writeFlightPlots(const std::string& dir, const FlightEvaluator& eval,
                     const model::Vec3& landmark_p_w);

}  // namespace pcvpc::evaluation
