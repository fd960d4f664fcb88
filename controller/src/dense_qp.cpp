#include "pcvpc/controller/dense_qp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace pcvpc::controller {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Relative size below which a direction or a new diagonal of R counts as zero.
constexpr double kEps = 1e-14;

}  // namespace

const char* toString(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kMaxIterations:
      return "iteration cap";
    case QpStatus::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

DenseQp::DenseQp(int max_variables) : max_n_(max_variables) {
  H_.setZero(max_n_, max_n_);
  L_.setZero(max_n_, max_n_);
  J0_.setZero(max_n_, max_n_);
  J_.setZero(max_n_, max_n_);
  R_.setZero(max_n_, max_n_);
  d_.setZero(max_n_);
  z_.setZero(max_n_);
  r_.setZero(max_n_);
  u_.setZero(max_n_);
  x_.setZero(max_n_);
  np_.setZero(max_n_);
  active_.setZero(max_n_);
}

bool DenseQp::setHessian(const Eigen::MatrixXd& H) {
  factor_ok_ = false;
  if (H.rows() != H.cols() || H.rows() < 1 || H.rows() > max_n_ || !H.allFinite()) return false;
  n_ = static_cast<int>(H.rows());
  H_.resize(n_, n_);
  H_ = H.selfadjointView<Eigen::Lower>();
  Eigen::LLT<Eigen::MatrixXd> llt(H_);
  if (llt.info() != Eigen::Success) return false;
  L_ = llt.matrixL();
  if (!L_.allFinite() || !(L_.diagonal().minCoeff() > 0.0)) return false;
  // J0 = L⁻ᵀ: solve Lᵀ J0 = I.
  J0_.setIdentity(n_, n_);
  L_.transpose().triangularView<Eigen::Upper>().solveInPlace(J0_);
  factor_ok_ = J0_.allFinite();
  return factor_ok_;
}

bool DenseQp::addConstraint(int q) {
  // Rotate d = Jᵀ n_p so that its entries below q vanish, applying the same rotations to the
  // columns of J; d's first q + 1 entries then form R's new column.
  const int n = n_;
  for (int j = n - 1; j >= q + 1; --j) {
    double cc = d_[j - 1];
    double ss = d_[j];
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    d_[j] = 0.0;
    ss /= h;
    cc /= h;
    if (cc < 0.0) {
      cc = -cc;
      ss = -ss;
      d_[j - 1] = -h;
    } else {
      d_[j - 1] = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = 0; k < n; ++k) {
      const double t1 = J_(k, j - 1);
      const double t2 = J_(k, j);
      J_(k, j - 1) = t1 * cc + t2 * ss;
      J_(k, j) = xny * (t1 + J_(k, j - 1)) - t2;
    }
  }
  R_.col(q).head(q + 1) = d_.head(q + 1);
  if (std::abs(d_[q]) <= kEps * r_norm_) return false;
  r_norm_ = std::max(r_norm_, std::abs(d_[q]));
  return true;
}

void DenseQp::dropConstraint(int pos, int q) {
  for (int i = pos; i + 1 < q; ++i) {
    active_[i] = active_[i + 1];
    u_[i] = u_[i + 1];
    R_.col(i) = R_.col(i + 1);
  }
  R_.col(q - 1).setZero();
  const int qn = q - 1;
  // R is upper Hessenberg from column pos on: restore the triangle with Givens rotations on rows
  // j, j + 1, applied to the columns j, j + 1 of J as well.
  for (int j = pos; j < qn; ++j) {
    double cc = R_(j, j);
    double ss = R_(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    cc /= h;
    ss /= h;
    R_(j + 1, j) = 0.0;
    if (cc < 0.0) {
      R_(j, j) = -h;
      cc = -cc;
      ss = -ss;
    } else {
      R_(j, j) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = j + 1; k < qn; ++k) {
      const double t1 = R_(j, k);
      const double t2 = R_(j + 1, k);
      R_(j, k) = t1 * cc + t2 * ss;
      R_(j + 1, k) = xny * (t1 + R_(j, k)) - t2;
    }
    for (int k = 0; k < n_; ++k) {
      const double t1 = J_(k, j);
      const double t2 = J_(k, j + 1);
      J_(k, j) = t1 * cc + t2 * ss;
      J_(k, j + 1) = xny * (J_(k, j) + t1) - t2;
    }
  }
}

QpResult DenseQp::solve(const Eigen::VectorXd& f, const Eigen::MatrixXd& A,
                        const Eigen::VectorXd& b, Eigen::VectorXd* x, Eigen::VectorXd* lambda,
                        double feasibility_tol) {
  QpResult res;
  const int n = n_;
  const int m = static_cast<int>(A.rows());
  if (slack_.size() < m) {  // grows once to the largest row count seen
    slack_.resize(m);
    row_scale_.resize(m);
  }
  if (!factor_ok_ || f.size() != n || A.cols() != n || b.size() != m || !f.allFinite() ||
      !A.allFinite() || b.hasNaN() || (b.array() == -kInf).any() || !(feasibility_tol >= 0.0)) {
    return res;  // kInvalidInput
  }
  // Rows are kept as n_iᵀ x ≥ b'_i with n_i = −a_i, b'_i = −b_i; slack s_i = b_i − a_iᵀ x.
  J_.topLeftCorner(n, n) = J0_.topLeftCorner(n, n);
  auto J = J_.topLeftCorner(n, n);
  auto xv = x_.head(n);
  xv.noalias() = -(J * (J.transpose() * f));  // −H⁻¹ f
  r_norm_ = 1.0;
  int q = 0;
  if (lambda) lambda->setZero(m);
  const int max_iter = 10 * (n + m) + 10;
  QpStatus status = QpStatus::kMaxIterations;
  bool stop = false;  // infeasible or degenerate: leaves both loops
  auto slack = slack_.head(m);
  auto row_scale = row_scale_.head(m);
  row_scale = A.rowwise().norm().cwiseMax(1.0);
  for (; res.iterations < max_iter;) {
    // Step 1: the most violated row (relative to its normal's size).
    int p = -1;
    double worst = 0.0;
    slack = b;
    slack.noalias() -= A * xv;
    for (int i = 0; i < m; ++i) {
      const double s = slack[i];
      if (s < -feasibility_tol) {
        const double scaled = s / row_scale[i];
        if (scaled < worst) {
          bool is_active = false;
          for (int a = 0; a < q; ++a) is_active = is_active || active_[a] == i;
          if (!is_active) {
            worst = scaled;
            p = i;
          }
        }
      }
    }
    if (p < 0) {
      status = QpStatus::kOptimal;
      break;
    }
    np_.head(n) = -A.row(p).transpose();
    double u_plus = 0.0;
    // Step 2: move towards satisfying row p, dropping rows whose multiplier reaches zero.
    bool added = false;
    while (!added && res.iterations < max_iter) {
      ++res.iterations;
      auto d = d_.head(n);
      d.noalias() = J.transpose() * np_.head(n);
      auto z = z_.head(n);
      z.noalias() = J.rightCols(n - q) * d.tail(n - q);
      auto r = r_.head(q);
      r = R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solve(d.head(q));
      // Partial (dual) step: the largest before an active multiplier reaches zero.
      double t1 = kInf;
      int drop = -1;
      for (int k = 0; k < q; ++k) {
        if (r[k] > 0.0 && u_[k] / r[k] < t1) {
          t1 = u_[k] / r[k];
          drop = k;
        }
      }
      // Full (primal) step: row p satisfied with equality.
      double t2 = kInf;
      const double zn = z.dot(np_.head(n));
      const double s_p = b[p] - A.row(p).dot(xv);
      if (z.squaredNorm() > kEps * kEps * (1.0 + d.squaredNorm()) && zn > 0.0) t2 = -s_p / zn;
      if (t2 <= 0.0) t2 = 0.0;  // already satisfied within round-off: add it as is
      const double t = std::min(t1, t2);
      if (!std::isfinite(t)) {
        status = QpStatus::kInfeasible;
        stop = true;
        break;
      }
      if (!std::isfinite(t2)) {
        // Row p is dependent on the active rows: a pure dual step, then drop.
        u_.head(q) -= t * r;
        u_plus += t;
        dropConstraint(drop, q);
        --q;
        continue;
      }
      xv.noalias() += t * z;
      u_.head(q) -= t * r;
      u_plus += t;
      if (t == t2) {
        if (q >= n || !addConstraint(q)) {
          // Numerically dependent on the active set although z ≠ 0: treat as degenerate.
          status = QpStatus::kMaxIterations;
          stop = true;
          break;
        }
        active_[q] = p;
        u_[q] = u_plus;
        ++q;
        added = true;
      } else {
        dropConstraint(drop, q);
        --q;
      }
    }
    if (stop) break;
  }
  res.active = q;
  res.status = status;
  if (status == QpStatus::kOptimal && xv.allFinite()) {
    *x = xv;
    res.objective = 0.5 * xv.dot(H_ * xv) + f.dot(xv);
    if (lambda) {
      for (int k = 0; k < q; ++k) (*lambda)[active_[k]] = std::max(0.0, u_[k]);
    }
  } else if (status == QpStatus::kOptimal) {
    res.status = QpStatus::kInvalidInput;
  }
  return res;
}

}  // namespace pcvpc::controller
