#pragma once
/// @file
/// The fastest quarter circle: the thrust-limited reference flown at a range of thrust margins,
/// each against the point-mass minimum time of the arc (beyond the paper, DESIGN §10).

#include "pcvpc/experiments/experiment.hpp"

namespace pcvpc::experiments {

/// Minimum time [s] of one rest-to-rest pass of a point mass along a horizontal circular arc of
/// `radius_m` and length `length_m` with total specific thrust ≤ c_max (gravity included, no
/// drag): the tangential acceleration is limited to sqrt(c_max² − g² − (v²/r)²), so the pass
/// accelerates at that limit to the middle and brakes symmetrically. Computed here by explicit
/// time integration, independently of the reference generator's profile.
double pointMassPassTime(double radius_m, double length_m, double c_max_m_s2, double gravity);

/// The trials, and a report that writes summary.json/.md and the figure; the report returns 0 when
/// a row has a pass time within 1.10 of the point-mass bound with ≥ 95 % success, 1 otherwise.
Campaign fastestArcCampaign(const ExperimentOptions& options);

}  // namespace pcvpc::experiments
