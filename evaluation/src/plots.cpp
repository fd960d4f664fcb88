#include "pcvpc/evaluation/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

namespace pcvpc::evaluation {

void writeColumns(const std::string& path, const std::string& header,
                  const std::vector<std::vector<double>>& rows) {
  std::ofstream f(path);
  f << "# " << header << "\n";
  f.precision(7);
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i)
      f << (i ? " " : "") << (std::isfinite(r[i]) ? r[i] : NAN);
    f << "\n";
  }
}

bool runGnuplot(const std::string& script_path, const std::string& script) {
  {
    std::ofstream f(script_path);
    f << script;
  }
  const std::string cmd = "gnuplot '" + script_path + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return false;
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int st = pclose(p);
  if (st != 0) {
    std::cerr << "gnuplot failed on " << script_path << ": " << out << std::endl;
    return false;
  }
  return true;
}

std::string imageFrameGnuplot(const ImageBounds& b) {
  auto rect = [](int id, const model::Vec2& lo, const model::Vec2& hi, const char* style) {
    std::ostringstream o;
    o.precision(4);
    o << "set object " << id << " rect from " << lo.x() << "," << lo.y() << " to " << hi.x() << ","
      << hi.y() << " fs empty border " << style << "\n";
    return o.str();
  };
  std::ostringstream o;
  o.precision(4);
  const double pad_x = 0.05 * (b.edge_max.x() - b.edge_min.x());
  const double pad_y = 0.05 * (b.edge_max.y() - b.edge_min.y());
  o << "set xlabel 's_x = x/z [-]'\nset ylabel 's_y = y/z [-] (down)'\n"
    << "set xrange [" << b.edge_min.x() - pad_x << ":" << b.edge_max.x() + pad_x << "]\n"
    << "set yrange [" << b.edge_max.y() + pad_y << ":" << b.edge_min.y() - pad_y << "]\n"
    << rect(1, b.edge_min, b.edge_max, "lc rgb 'black'")
    << rect(2, b.fov_min, b.fov_max, "lc rgb 'red' dt 2");
  return o.str();
}

int writeFlightPlots(const std::string& dir, const FlightEvaluator& eval,
                     const model::Vec3& landmark_p_w) {
  std::vector<std::vector<double>> track, ref, feat;
  for (const auto& p : eval.track()) {
    track.push_back(
        {p.t_s, p.p_w.x(), p.p_w.y(), p.p_w.z(), p.s_x, p.s_y, p.d, p.tracking_error_m});
    if (p.has_ref) ref.push_back({p.t_s, p.p_ref_w.x(), p.p_ref_w.y(), p.p_ref_w.z()});
  }
  for (const auto& f : eval.features()) feat.push_back({f.t_s, f.s_x, f.s_y, f.d});
  writeColumns(dir + "/track.dat", "t_s x_m y_m z_m s_x s_y d_m tracking_error_m", track);
  writeColumns(dir + "/reference.dat", "t_s x_m y_m z_m", ref);
  writeColumns(dir + "/features.dat", "t_s s_x s_y d_m (detections)", feat);
  writeColumns(dir + "/landmark.dat", "x_m y_m z_m",
               {{landmark_p_w.x(), landmark_p_w.y(), landmark_p_w.z()}});
  const std::string head = "set terminal pngcairo size 900,700 font 'Sans,11'\nset grid\n";
  int n = 0;
  const bool has_ref = !ref.empty();
  n += runGnuplot(dir + "/path.gp",
                  head + "set output '" + dir +
                      "/path.png'\nset title 'Path (top view)'\n"
                      "set xlabel 'x_W [m]'\nset ylabel 'y_W [m]'\nset size ratio -1\n"
                      "plot '" +
                      dir + "/track.dat' u 2:3 w l lw 2 t 'flown'" +
                      (has_ref ? ", '" + dir + "/reference.dat' u 2:3 w l dt 2 lw 1.5 t 'reference'"
                               : std::string()) +
                      ", '" + dir +
                      "/landmark.dat' u 1:2 w p pt 7 ps 2 t 'landmark (tag centre)'\n");
  n += runGnuplot(
      dir + "/altitude.gp",
      head + "set output '" + dir +
          "/altitude.png'\nset title 'Altitude'\n"
          "set xlabel 'time [s]'\nset ylabel 'z_W [m]'\n"
          "plot '" +
          dir + "/track.dat' u 1:4 w l lw 2 t 'flown'" +
          (has_ref ? ", '" + dir + "/reference.dat' u 1:4 w l dt 2 t 'reference'" : std::string()) +
          "\n");
  n += runGnuplot(
      dir + "/image.gp",
      head + "set output '" + dir +
          "/image.png'\nset title 'Tag centre in the image (true), coloured by distance'\n" +
          imageFrameGnuplot(eval.spec().image) +
          "set cblabel 'distance [m]'\nset palette rgb 33,13,10\n"
          "plot '" +
          dir +
          "/track.dat' u 5:6:7 w p pt 7 ps 0.4 lc palette t 'feature (image edge black, FOV "
          "constraint red)'\n");
  return n;
}

}  // namespace pcvpc::evaluation
