#include "estimation/interaction_matrix/synthetic_plant.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace pliant::dlo {

Eigen::Matrix<double, Eigen::Dynamic, 2> SyntheticPlant::contour(const Vector6& r) const {
  const Eigen::Vector2d p1(r(0), r(1)), p2(r(3), r(4));
  const double chord = (p2 - p1).norm();
  if (!(chord > 1e-9)) throw std::invalid_argument("SyntheticPlant: grippers coincide");
  const Eigen::Vector2d m1 = stiffness * chord * Eigen::Vector2d(std::cos(r(2)), std::sin(r(2)));
  const Eigen::Vector2d m2 = stiffness * chord * Eigen::Vector2d(std::cos(r(5)), std::sin(r(5)));
  const int dense = 20 * points;
  std::vector<Eigen::Vector2d> q(static_cast<std::size_t>(dense + 1));
  std::vector<double> s(static_cast<std::size_t>(dense + 1), 0.0);
  for (int i = 0; i <= dense; ++i) {
    const double t = static_cast<double>(i) / dense, t2 = t * t, t3 = t2 * t;
    q[static_cast<std::size_t>(i)] = (2 * t3 - 3 * t2 + 1) * p1 + (t3 - 2 * t2 + t) * m1 + (-2 * t3 + 3 * t2) * p2 +
                                     (t3 - t2) * m2;
    if (i > 0)
      s[static_cast<std::size_t>(i)] =
          s[static_cast<std::size_t>(i - 1)] + (q[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i - 1)]).norm();
  }
  const double total = s.back();
  Eigen::Matrix<double, Eigen::Dynamic, 2> C(points, 2);
  const double ca = std::cos(camera_angle), sa = std::sin(camera_angle);
  std::size_t j = 0;
  for (int k = 0; k < points; ++k) {
    const double target = total * k / (points - 1);
    while (j + 1 < s.size() - 1 && s[j + 1] < target) ++j;
    const double seg = s[j + 1] - s[j];
    const double a = seg > 0 ? (target - s[j]) / seg : 0.0;
    const Eigen::Vector2d p = (1 - a) * q[j] + a * q[j + 1];
    C(k, 0) = u0 + focal_px_per_m * (ca * p.x() - sa * p.y());
    C(k, 1) = v0 - focal_px_per_m * (sa * p.x() + ca * p.y());
  }
  return C;
}

Eigen::MatrixXd SyntheticPlant::contour_jacobian(const Vector6& r, double h) const {
  Eigen::MatrixXd J(2 * points, 6);
  for (int c = 0; c < 6; ++c) {
    Vector6 a = r, b = r;
    a(c) += h;
    b(c) -= h;
    const auto Ca = contour(a), Cb = contour(b);
    for (int k = 0; k < points; ++k) {
      J(2 * k, c) = (Ca(k, 0) - Cb(k, 0)) / (2 * h);
      J(2 * k + 1, c) = (Ca(k, 1) - Cb(k, 1)) / (2 * h);
    }
  }
  return J;
}

}  // namespace pliant::dlo
