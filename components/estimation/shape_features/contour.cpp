#include "estimation/shape_features/contour.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::dlo {

namespace {
void check_pair(const Contour& a, const Contour& b, const char* what) {
  if (a.rows() == 0 || a.rows() != b.rows())
    throw std::invalid_argument(std::string(what) + ": contours must have the same, non-zero number of points (got " +
                                std::to_string(a.rows()) + " and " + std::to_string(b.rows()) + ")");
  if (!a.allFinite() || !b.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite contour point");
}
}  // namespace

Eigen::VectorXd stack(const Contour& contour) {
  Eigen::VectorXd c(2 * contour.rows());
  for (Eigen::Index i = 0; i < contour.rows(); ++i) {
    c[2 * i] = contour(i, 0);
    c[2 * i + 1] = contour(i, 1);
  }
  return c;
}

Contour unstack(const Eigen::VectorXd& c) {
  if (c.size() % 2 != 0)
    throw std::invalid_argument("unstack: stacked contour has odd size " + std::to_string(c.size()));
  Contour out(c.size() / 2, 2);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    out(i, 0) = c[2 * i];
    out(i, 1) = c[2 * i + 1];
  }
  return out;
}

double average_shape_error(const Contour& contour, const Contour& target) {
  check_pair(contour, target, "average_shape_error");
  return (contour - target).rowwise().norm().mean();
}

Contour resample_arc_length(const Contour& c, int K) {
  if (c.rows() < 2 || K < 2) throw std::invalid_argument("resample_arc_length: need >= 2 points and K >= 2");
  if (!c.allFinite()) throw std::invalid_argument("resample_arc_length: non-finite contour point");
  const Eigen::Index n = c.rows();
  Eigen::VectorXd s(n);
  s(0) = 0.0;
  for (Eigen::Index i = 1; i < n; ++i) s(i) = s(i - 1) + (c.row(i) - c.row(i - 1)).norm();
  const double total = s(n - 1);
  Contour out(K, 2);
  if (!(total > 0.0)) {
    for (int k = 0; k < K; ++k) out.row(k) = c.row(0);
    return out;
  }
  Eigen::Index j = 0;
  for (int k = 0; k < K; ++k) {
    const double target = total * static_cast<double>(k) / static_cast<double>(K - 1);
    while (j + 2 < n && s(j + 1) < target) ++j;
    const double seg = s(j + 1) - s(j);
    const double a = seg > 0.0 ? std::clamp((target - s(j)) / seg, 0.0, 1.0) : 0.0;
    out.row(k) = (1.0 - a) * c.row(j) + a * c.row(j + 1);
  }
  return out;
}

double rms_point_distance(const Contour& a, const Contour& b) {
  check_pair(a, b, "rms_point_distance");
  return std::sqrt((a - b).rowwise().squaredNorm().mean());
}

}  // namespace pliant::dlo
