#include "pcvpc/experiments/course_bound.hpp"

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <stdexcept>

namespace pcvpc::experiments {
namespace {

using model::Vec3;

/// The transcription: variables x = [a_0 … a_{N−1} (3 each), T_0 … T_{M−1}].
struct Transcription {
  Vec3 start;
  std::vector<Vec3> gates;
  std::vector<int> k;       ///< intervals per leg
  std::vector<int> first;   ///< first interval of each leg
  std::vector<int> leg_of;  ///< leg of each interval
  int n_intervals = 0;
  double c_max = 16.0, g = 9.81;

  int numVariables() const { return 3 * n_intervals + static_cast<int>(gates.size()); }
  int timeIndex(int leg) const { return 3 * n_intervals + leg; }
  Vec3 accel(const double* x, int n) const { return Vec3(x[3 * n], x[3 * n + 1], x[3 * n + 2]); }

  /// Interval lengths and start times for the leg durations in x.
  void times(const double* x, std::vector<double>* dt, std::vector<double>* t0) const {
    dt->resize(n_intervals);
    t0->resize(n_intervals + 1);
    (*t0)[0] = 0.0;
    for (int n = 0; n < n_intervals; ++n) {
      const int leg = leg_of[n];
      (*dt)[n] = x[timeIndex(leg)] / k[leg];
      (*t0)[n + 1] = (*t0)[n] + (*dt)[n];
    }
  }

  /// Gate constraints h (3 per leg): p(t_e) − gate with p(t_e) = p_0 + Σ_{n<e} a_n c_n,
  /// c_n = dt_n (t_e − t_n − dt_n / 2) for an interval n that ends before t_e (v_0 = 0).
  /// grad (row-major, 3M × numVariables) when non-null.
  void gateResiduals(const double* x, double* h, double* grad) const {
    std::vector<double> dt, t0;
    times(x, &dt, &t0);
    const int nv = numVariables();
    const int m = static_cast<int>(gates.size());
    if (grad) std::fill(grad, grad + 3 * m * nv, 0.0);
    for (int leg = 0; leg < m; ++leg) {
      const int e = first[leg] + k[leg];  // intervals before the end of this leg
      const double te = t0[e];
      Vec3 p = start;
      for (int n = 0; n < e; ++n) {
        const double c = dt[n] * (te - t0[n] - 0.5 * dt[n]);
        const Vec3 a = accel(x, n);
        p += c * a;
        if (!grad) continue;
        for (int i = 0; i < 3; ++i) grad[(3 * leg + i) * nv + 3 * n + i] = c;
        // ∂c_n/∂T_q through dt_n, t_e and t_n.
        const int ln = leg_of[n];
        const int jn = n - first[ln];
        for (int q = 0; q <= leg; ++q) {
          const double ddt = q == ln ? 1.0 / k[q] : 0.0;
          const double dte = 1.0;  // q ≤ leg
          const double dtn = q < ln ? 1.0 : (q == ln ? static_cast<double>(jn) / k[q] : 0.0);
          const double dc = ddt * (te - t0[n] - 0.5 * dt[n]) + dt[n] * (dte - dtn - 0.5 * ddt);
          for (int i = 0; i < 3; ++i) grad[(3 * leg + i) * nv + timeIndex(q)] += dc * a[i];
        }
      }
      const Vec3 r = p - gates[leg];
      for (int i = 0; i < 3; ++i) h[3 * leg + i] = r[i];
    }
  }

  /// Thrust constraints (‖a_n + g e_z‖² − c_max²) / c_max² ≤ 0, one per interval.
  void thrustResiduals(const double* x, double* c, double* grad) const {
    const int nv = numVariables();
    if (grad) std::fill(grad, grad + n_intervals * nv, 0.0);
    const double s = 1.0 / (c_max * c_max);
    for (int n = 0; n < n_intervals; ++n) {
      const Vec3 f = accel(x, n) + Vec3(0.0, 0.0, g);
      c[n] = s * (f.squaredNorm() - c_max * c_max);
      if (!grad) continue;
      for (int i = 0; i < 3; ++i) grad[n * nv + 3 * n + i] = 2.0 * s * f[i];
    }
  }
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  const auto* tr = static_cast<const Transcription*>(data);
  double sum = 0.0;
  if (grad) std::fill(grad, grad + n, 0.0);
  for (std::size_t leg = 0; leg < tr->gates.size(); ++leg) {
    sum += x[tr->timeIndex(static_cast<int>(leg))];
    if (grad) grad[tr->timeIndex(static_cast<int>(leg))] = 1.0;
  }
  return sum;
}

void gateConstraint(unsigned, double* result, unsigned, const double* x, double* grad, void* data) {
  static_cast<const Transcription*>(data)->gateResiduals(x, result, grad);
}

void thrustConstraint(unsigned, double* result, unsigned, const double* x, double* grad,
                      void* data) {
  static_cast<const Transcription*>(data)->thrustResiduals(x, result, grad);
}

}  // namespace

CourseBound pointMassCourseTime(const Vec3& start_w, const std::vector<Vec3>& gates_w,
                                const CourseBoundOptions& opt) {
  if (gates_w.empty()) throw std::invalid_argument("course bound: no gates");
  if (!start_w.allFinite() ||
      std::any_of(gates_w.begin(), gates_w.end(), [](const Vec3& g) { return !g.allFinite(); }))
    throw std::invalid_argument("course bound: non-finite start or gate");
  const int m = static_cast<int>(gates_w.size());
  constexpr int kMinPerLeg = 8;
  constexpr int kCoarsestIntervals = 40;  // solved from the heuristic start
  if (opt.intervals < kMinPerLeg * m)
    throw std::invalid_argument("course bound: need at least 8 intervals per leg");
  if (!(opt.c_max_m_s2 > opt.gravity_m_s2))
    throw std::invalid_argument("course bound: c_max must exceed gravity");

  Transcription tr;
  tr.start = start_w;
  tr.gates = gates_w;
  tr.c_max = opt.c_max_m_s2;
  tr.g = opt.gravity_m_s2;
  // Intervals per leg by straight length, at least kMinPerLeg each.
  std::vector<double> len(m);
  double total = 0.0;
  for (int i = 0; i < m; ++i) {
    len[i] = std::max(1e-3, (gates_w[i] - (i == 0 ? start_w : gates_w[i - 1])).norm());
    total += len[i];
  }
  int assigned = 0;
  for (int i = 0; i < m; ++i) {
    const int extra = opt.intervals - kMinPerLeg * m;
    const int ki = kMinPerLeg + static_cast<int>(std::floor(extra * len[i] / total));
    tr.k.push_back(ki);
    assigned += ki;
  }
  tr.k.back() += opt.intervals - assigned;
  for (int i = 0; i < m; ++i) {
    tr.first.push_back(tr.n_intervals);
    for (int j = 0; j < tr.k[i]; ++j) tr.leg_of.push_back(i);
    tr.n_intervals += tr.k[i];
  }

  const int nv = tr.numVariables();
  std::vector<double> x(nv, 0.0);
  Vec3 p = start_w, v = Vec3::Zero();
  if (opt.intervals >= 2 * kMinPerLeg * m && opt.intervals > kCoarsestIntervals) {
    // Mesh refinement: solve a transcription half as fine and start from it (each interval takes
    // the acceleration of the coarse interval at the same fraction of its leg). SLSQP's dense
    // subproblem costs O(n³) per iteration; from a good start the fine level needs few.
    CourseBoundOptions coarse_opt = opt;
    coarse_opt.intervals = opt.intervals / 2;
    const CourseBound coarse = pointMassCourseTime(start_w, gates_w, coarse_opt);
    int coarse_first = 0;
    for (int i = 0; i < m; ++i) {
      const int kc = coarse.leg_intervals[i];
      for (int j = 0; j < tr.k[i]; ++j) {
        const int jc = std::min(kc - 1, static_cast<int>((j + 0.5) / tr.k[i] * kc));
        const Vec3& a = coarse.a_w[coarse_first + jc];
        for (int c = 0; c < 3; ++c) x[3 * (tr.first[i] + j) + c] = a[c];
      }
      x[tr.timeIndex(i)] = coarse.leg_time_s[i];
      coarse_first += kc;
    }
  } else {
    // Each leg at a constant acceleration that reaches its gate, timed as a straight dash at
    // half the horizontal thrust from rest through the cumulative length.
    const double a_h = std::sqrt(tr.c_max * tr.c_max - tr.g * tr.g);
    double s_cum = 0.0, t_prev = 0.0;
    for (int i = 0; i < m; ++i) {
      s_cum += len[i];
      const double t_cum = std::sqrt(2.0 * s_cum / (0.5 * a_h));
      const double T = std::max(0.05, t_cum - t_prev);
      t_prev = t_cum;
      const Vec3 a = 2.0 * (gates_w[i] - p - v * T) / (T * T);
      for (int j = 0; j < tr.k[i]; ++j)
        for (int c = 0; c < 3; ++c) x[3 * (tr.first[i] + j) + c] = a[c];
      x[tr.timeIndex(i)] = T;
      p = gates_w[i];
      v += a * T;
    }
  }

  nlopt::opt solver(nlopt::LD_SLSQP, nv);
  // Only the leg times are boxed: the thrust constraint bounds every acceleration already, and
  // SLSQP turns each finite bound into a row of its subproblem.
  std::vector<double> lo(nv, -HUGE_VAL), hi(nv, HUGE_VAL);
  solver.set_lower_bounds(lo);
  solver.set_upper_bounds(hi);
  solver.set_min_objective(objective, &tr);
  solver.add_equality_mconstraint(gateConstraint, &tr, std::vector<double>(3 * m, 1e-9));
  solver.add_inequality_mconstraint(thrustConstraint, &tr,
                                    std::vector<double>(tr.n_intervals, 1e-10));
  solver.set_ftol_rel(1e-12);
  solver.set_xtol_rel(1e-10);
  solver.set_maxeval(opt.max_evaluations);

  CourseBound out;
  double f = 0.0;
  nlopt::result res = nlopt::FAILURE;
  try {
    res = solver.optimize(x, f);
    out.message = "nlopt result " + std::to_string(static_cast<int>(res));
  } catch (const std::exception& e) {
    out.message = e.what();  // x holds the last iterate
  }
  out.evaluations = solver.get_numevals();

  // The solution, integrated exactly, and how well it meets the constraints.
  std::vector<double> t0;
  tr.times(x.data(), &out.dt_s, &t0);
  out.time_s = 0.0;
  for (int i = 0; i < m; ++i) {
    out.leg_time_s.push_back(x[tr.timeIndex(i)]);
    out.time_s += x[tr.timeIndex(i)];
  }
  out.leg_intervals = tr.k;
  p = start_w;
  v = Vec3::Zero();
  out.p_w.push_back(p);
  out.v_w.push_back(v);
  for (int n = 0; n < tr.n_intervals; ++n) {
    const Vec3 a = tr.accel(x.data(), n);
    const double dt = out.dt_s[n];
    p += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    out.a_w.push_back(a);
    out.p_w.push_back(p);
    out.v_w.push_back(v);
    out.max_thrust_excess_m_s2 =
        std::max(out.max_thrust_excess_m_s2, (a + Vec3(0.0, 0.0, tr.g)).norm() - tr.c_max);
  }
  for (int i = 0; i < m; ++i)
    out.max_gate_error_m =
        std::max(out.max_gate_error_m, (out.p_w[tr.first[i] + tr.k[i]] - gates_w[i]).norm());
  const bool stopped_on_tolerance =
      res == nlopt::SUCCESS || res == nlopt::FTOL_REACHED || res == nlopt::XTOL_REACHED;
  out.converged =
      stopped_on_tolerance && out.max_gate_error_m < 1e-5 && out.max_thrust_excess_m_s2 < 1e-6;
  return out;
}

}  // namespace pcvpc::experiments
