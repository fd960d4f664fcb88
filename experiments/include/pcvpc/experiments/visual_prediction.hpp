#pragma once
/// @file
/// Visual prediction study (paper §V-C, Fig. 7): along an aggressive flight of the
/// full stack, predict the tag centre's image over the MPC horizon (N = 20, dt = 0.05 s) from the
/// TRUE state at many start times with
///   (a) the bearing-vector model: (q_cl, d) with q̇_cl, ḋ of eq. (5) (PcvpcModel::f), and
///   (b) the classical homogeneous model: (x, y, Z) with ṡ = L_s(x, y, Z) [v_c; ω_c],
///       Ż = −v_z − ω_x y Z + ω_y x Z (model::homogeneousFeatureStep),
/// and compare both with the true image of the real camera at the future times. This is evaluation:
/// it reads the simulator's ground truth.
///
/// Both models are driven by the SAME camera twist sequence, one constant (v_c, ω_c) per interval,
/// so the comparison isolates the image parametrisation:
///   - twist "truth": the mean over the interval of the true twist (PcvpcModel::cameraTwist of the
///     true v_w, q_wb, ω_b; trapezoid over the 100 Hz truth samples, second-order accurate);
///   - twist "model": the twist of the body state predicted like the MPC does (PcvpcModel::step of
///     v_w, q_wb from the true initial state with the true inputs c = Σ rotor thrust / m and ω_b
///     held over each interval; trapezoid of the twists at both ends of the interval). Its error
///     adds what the MPC's rigid-body prediction gets wrong (drag, motor lag, rate-loop tracking).
/// Depth/distance noise: the initial Z and d are both multiplied by (1 + e), e = ±σ with a random
/// sign per window (the same e for both models: a paired comparison). Since Z = d·n_z the relative
/// error is the same for both parametrisations.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pcvpc/experiments/experiment.hpp"
#include "pcvpc/model/pcvpc_model.hpp"

namespace pcvpc::experiments {

/// One ground-truth sample (SIM_TRUTH).
struct TruthSample {
  std::int64_t utime = 0;                 ///< [us]
  model::Vec3 v_w = model::Vec3::Zero();  ///< [m/s]
  model::Quat q_wb = model::Quat::Identity();
  model::Vec3 omega_b = model::Vec3::Zero();   ///< [rad/s]
  model::Quat q_cl = model::Quat::Identity();  ///< true bearing quaternion in the real camera
  double d = 0;                                ///< true camera → tag-centre distance [m]
  double thrust_m_s2 = 0;                      ///< Σ rotor thrust / mass [m/s²]
  double mission_time_s = 0;                   ///< NaN before the mission clock starts [s]
};

enum class TwistSource { kTruth, kModel };

struct PredictionSetup {
  int horizon = 20;    ///< N [-]
  double dt_s = 0.05;  ///< interval [s]
  TwistSource twist = TwistSource::kTruth;
  double depth_error = 0.0;  ///< relative error e on the initial Z and d [-]
};

/// True and predicted feature over one window, nodes k = 0..N.
struct WindowPrediction {
  std::size_t start_index = 0;
  double mission_time_s = 0;  ///< at node 0 [s]
  bool finite = true;         ///< false when a prediction became non-finite (e.g. Z → 0)
  std::vector<model::Vec2> s_true, s_bearing, s_homogeneous;     ///< real camera [-]
  std::vector<model::Vec2> sv_true, sv_bearing, sv_homogeneous;  ///< virtual camera [-]
  std::vector<double> d_true, d_bearing, d_homogeneous;          ///< distance [m]
};

/// One RK4 step of length dt of the bearing-vector feature (q_cl, d) with the body part of x
/// (v_w, q_wb) and the body rate ω_b frozen, i.e. with the constant camera twist
/// cameraTwist(q_wb, v_w, ω_b); the derivative is PcvpcModel::f (eq. (5)), q_cl is renormalised.
/// The body part of the result equals that of x.
model::State bearingFeatureStepConstantTwist(const model::PcvpcModel& m, const model::State& x,
                                             const model::Vec3& omega_b, double dt);

/// Body state (v_w, q_wb) and body rate that give the camera twist (v_c, ω_c) for m's mount:
/// the inverse of PcvpcModel::cameraTwist at identity body attitude.
void bodyStateForTwist(const model::PcvpcModel& m, const model::Vec3& v_c,
                       const model::Vec3& omega_c, model::Vec3* v_w, model::Vec3* omega_b);

/// Predicts the window starting at truth[i0]; `stride` truth samples per interval dt. Returns false
/// when the window is unusable: samples not on a uniform grid, the window runs past the end, or the
/// true tag centre is not well in front of the camera (n_z < 0.1) at some node.
bool predictWindow(const std::vector<TruthSample>& truth, std::size_t i0, int stride,
                   const PredictionSetup& setup, const model::PcvpcModel& model,
                   WindowPrediction* out);

/// The visual-prediction experiment: one (or --trials) quarter-circle flight(s) of the full stack
/// at --speeds[0] (default 9 m/s); windows every 0.05 s of mission time; twists truth/model × depth
/// noise 0/5/10 % × bearing/homogeneous. Writes summary.json (rows: trials = windows, successes =
/// windows with a finite prediction, twist, model, depth_noise_percent, error statistics at horizon
/// steps), summary.md, error_vs_step.png (Fig. 7b), error_vs_step_depth_noise.png,
/// prediction_image.png (Fig. 7a); error_vs_step.csv, windows.csv and the plot data to the data
/// directory. The report returns 0 when windows were
/// evaluated, 1 when none could be.
Campaign visualPredictionCampaign(const ExperimentOptions& opt);

}  // namespace pcvpc::experiments
