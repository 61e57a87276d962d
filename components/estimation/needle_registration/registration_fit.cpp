#include "estimation/needle_registration/registration_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <stdexcept>

#include <Eigen/SVD>
#include <fmt/format.h>

namespace pliant::needle_registration {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Residuals of one station with the rotation R = exp(delta) R0 (R0 applied beforehand to
// the task-frame centre q and axis b) and the translation t, whitened per group.
struct StationResidual {
  Eigen::Vector3d q, b, p, a;
  double wp, wa;
  template <typename T>
  bool operator()(const T* delta, const T* t, T* r) const {
    const T qi[3] = {T(q.x()), T(q.y()), T(q.z())};
    const T bi[3] = {T(b.x()), T(b.y()), T(b.z())};
    T rq[3], rb[3];
    ceres::AngleAxisRotatePoint(delta, qi, rq);
    ceres::AngleAxisRotatePoint(delta, bi, rb);
    for (int k = 0; k < 3; ++k) {
      r[k] = T(wp) * (rq[k] + t[k] - T(p[k]));
      r[3 + k] = T(wa) * (rb[k] - T(a[k]));
    }
    return true;
  }
};

void check_stations(const std::vector<Station>& s, const FitOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("registration fit options: " + why);
  if (static_cast<int>(s.size()) < o.min_stations)
    throw std::invalid_argument(fmt::format("registration: {} stations, at least {} needed (the unit must visit "
                                            "{} distinct encoder poses with the fixture coil tracked)",
                                            s.size(), o.min_stations, o.min_stations));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Station& st = s[i];
    if (!(std::isfinite(st.depth) && std::isfinite(st.angle) && st.position.allFinite() && st.axis.allFinite()))
      throw std::invalid_argument(fmt::format("registration: station {} holds a non-finite value", i));
    if (st.axis.norm() < 0.5)
      throw std::invalid_argument(fmt::format("registration: station {}: mean coil axis of length {:.3f} (the frames' "
                                              "axes disagree or are zero)",
                                              i, st.axis.norm()));
  }
}

}  // namespace

bool FitOptions::IsValid(std::string* why) const {
  auto bad = [why](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (min_stations < 3) return bad("min_stations must be >= 3");
  if (!(std::isfinite(min_spread) && min_spread > 0.0)) return bad("min_spread must be finite and > 0");
  if (!(std::isfinite(huber_scale) && huber_scale > 0.0)) return bad("huber_scale must be finite and > 0");
  return true;
}

Eigen::Isometry3d pose_from_mm_deg(const std::vector<double>& v, const std::string& what) {
  if (v.size() != 6)
    throw std::invalid_argument(fmt::format("{}: needs 6 numbers (x y z mm, roll pitch yaw deg), got {}", what, v.size()));
  for (double x : v)
    if (!std::isfinite(x)) throw std::invalid_argument(what + ": holds a non-finite value");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rpy(v[3] * kDeg, v[4] * kDeg, v[5] * kDeg);
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
  return T;
}

std::array<double, 6> mm_deg_from_pose(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  // R = Rz(yaw) Ry(pitch) Rx(roll): pitch = -asin(R20), away from the pitch = +-90 deg singularity.
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const Eigen::Vector3d t = T.translation() * 1e3;
  return {t.x(), t.y(), t.z(), roll / kDeg, pitch / kDeg, yaw / kDeg};
}

Eigen::Isometry3d fixture_in_task(const Eigen::Isometry3d& mount, double depth, double angle) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, depth);
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T * mount;
}

Fit fit_registration(const std::vector<Station>& stations, const Eigen::Isometry3d& mount, const FitOptions& o) {
  check_stations(stations, o);
  const int n = static_cast<int>(stations.size());
  std::vector<Eigen::Vector3d> src(n), axis_task(n), dst(n), axis_meas(n);
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d F = fixture_in_task(mount, stations[i].depth, stations[i].angle);
    src[i] = F.translation();
    axis_task[i] = F.linear().col(2);
    dst[i] = stations[i].position;
    axis_meas[i] = stations[i].axis.normalized();
    ms += src[i];
    md += dst[i];
  }
  ms /= n;
  md /= n;

  // Geometry of the visited poses: the centres must not all sit at one point or on one line.
  Eigen::MatrixXd C(n, 3);
  for (int i = 0; i < n; ++i) C.row(i) = (src[i] - ms).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> geo(C);
  const double spread1 = geo.singularValues()(0) / std::sqrt(static_cast<double>(n));
  const double spread2 = geo.singularValues()(1) / std::sqrt(static_cast<double>(n));
  if (spread1 < o.min_spread)
    throw std::invalid_argument(fmt::format("registration: degenerate stations: the {} fixture poses all lie at one "
                                            "point (spread {:.3f} mm < {:.3f} mm); visit several depths and angles",
                                            n, spread1 * 1e3, o.min_spread * 1e3));
  if (spread2 < o.min_spread)
    throw std::invalid_argument(fmt::format("registration: degenerate stations: the {} fixture poses lie on one line "
                                            "(spread across it {:.3f} mm < {:.3f} mm); visit several shaft angles",
                                            n, spread2 * 1e3, o.min_spread * 1e3));

  // Kabsch start: R0 maps the centred task centres onto the centred tracked ones.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) H += (src[i] - ms) * (dst[i] - md).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R0 = svd.matrixV() * D * svd.matrixU().transpose();

  double delta[3] = {0, 0, 0};
  Eigen::Vector3d t0 = md - R0 * ms;
  double t[3] = {t0.x(), t0.y(), t0.z()};
  // Spec-sized weights for the first pass (1 mm, 0.5 deg per frame); the second pass uses
  // the groups' own residual RMS.
  double sp = 1e-3, sa = 0.5 * kDeg;
  Fit fit;
  fit.stations = n;
  for (int pass = 0; pass < 2; ++pass) {
    ceres::Problem problem;
    for (int i = 0; i < n; ++i) {
      auto* f = new StationResidual{R0 * src[i], R0 * axis_task[i], dst[i], axis_meas[i], 1.0 / sp, 1.0 / sa};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<StationResidual, 6, 3, 3>(f),
                               new ceres::HuberLoss(o.huber_scale), delta, t);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &problem, &sum);
    fit.iterations += static_cast<int>(sum.iterations.size());
    if (!sum.IsSolutionUsable())
      throw std::invalid_argument("registration: the fit did not converge: " + sum.message);

    Eigen::Matrix3d Rd;
    ceres::AngleAxisToRotationMatrix(delta, ceres::ColumnMajorAdapter3x3(Rd.data()));
    const Eigen::Matrix3d R = Rd * R0;
    const Eigen::Vector3d tv(t[0], t[1], t[2]);
    double sum_p = 0.0, sum_a = 0.0, max_p = 0.0;
    for (int i = 0; i < n; ++i) {
      const double ep = (R * src[i] + tv - dst[i]).norm();
      const double ea = std::acos(std::clamp((R * axis_task[i]).dot(axis_meas[i]), -1.0, 1.0));
      sum_p += ep * ep;
      sum_a += ea * ea;
      max_p = std::max(max_p, ep);
    }
    fit.tracker_from_task.linear() = R;
    fit.tracker_from_task.translation() = tv;
    fit.position_rms = std::sqrt(sum_p / n);
    fit.axis_rms = std::sqrt(sum_a / n);
    fit.max_position_residual = max_p;
    // Per-component sigmas with the 6 fitted parameters' share of the 5 n measured degrees
    // of freedom (3 per centre, 2 per axis) taken out; floors keep a noise-free input finite.
    const double dof_scale = std::sqrt(5.0 * n / std::max(1.0, 5.0 * n - 6.0));
    sp = std::max(1e-7, dof_scale * std::sqrt(sum_p / (3.0 * n)));
    sa = std::max(1e-7, dof_scale * std::sqrt(sum_a / (2.0 * n)));

    if (pass == 1) {
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> blocks{{delta, delta}, {t, t}};
      if (cov.Compute(blocks, &problem)) {
        double cd[9], ct[9];
        cov.GetCovarianceBlock(delta, delta, cd);
        cov.GetCovarianceBlock(t, t, ct);
        for (int k = 0; k < 3; ++k) {
          fit.rotation_se[k] = std::sqrt(std::max(0.0, cd[4 * k]));
          fit.translation_se[k] = std::sqrt(std::max(0.0, ct[4 * k]));
        }
      } else {
        fit.rotation_se.setConstant(std::nan(""));
        fit.translation_se.setConstant(std::nan(""));
      }
    }
  }
  return fit;
}

}  // namespace pliant::needle_registration
