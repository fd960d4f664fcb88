#pragma once
/// @file
/// Orbits around a landmark (beyond the paper: its § Limitations says PCVPC cannot circle the
/// landmark): full circles around the square post of config/scenarios/orbit_post.yaml, whose four
/// faces carry a tag each and which perception measures as one landmark (a tag bundle), facing its
/// centre with the thrust-limited speed profile and the heading virtual camera
/// (ocp.heading_virtual_camera). Rows per radius and speed, and a row with the post's front tag as
/// a single-tag landmark.

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// The speed at which a circle of radius r [m] needs all the specific thrust c_max [m/s²] for its
/// centripetal acceleration: sqrt(r · sqrt(c_max² − g²)) [m/s].
double orbitThrustSpeed(double radius_m, double c_max_m_s2, double gravity);
/// The speed at which the turn's forward pitch atan(v² / (r g)) equals the vertical FOV bound
/// atan(s_bound) plus the landmark's depression atan(Δh / r) (the vehicle Δh above it) [m/s].
double orbitFovSpeed(double radius_m, double height_m, double s_bound, double gravity);

/// The trials and the report (summary.json/.md, trials.csv, the top view and the tag-use figure);
/// the report returns 0 when every trial of the r = 6 m, 6 m/s bundle row succeeds, 1 otherwise.
Campaign orbitCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
