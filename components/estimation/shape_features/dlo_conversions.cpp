#include "estimation/shape_features/dlo_conversions.hpp"

#include <cmath>

namespace pliant::dlo {

bool contour_from_msg(const sensing::Contour2D& msg, Contour* out, std::string* why) {
  if (msg.quality() != sensing::CONTOUR_OK) {
    if (why) *why = msg.reason().empty() ? "contour quality not OK" : "contour rejected: " + msg.reason();
    return false;
  }
  const auto& p = msg.points();
  if (p.size() < 2) {
    if (why) *why = "contour has fewer than 2 points";
    return false;
  }
  out->resize(static_cast<Eigen::Index>(p.size()), 2);
  for (std::size_t i = 0; i < p.size(); ++i) {
    (*out)(static_cast<Eigen::Index>(i), 0) = p[i].x();
    (*out)(static_cast<Eigen::Index>(i), 1) = p[i].y();
  }
  if (!out->allFinite()) {
    if (why) *why = "contour has non-finite points";
    return false;
  }
  return true;
}

Pose6d pose_from_msg(const actuation::DualGripperState& msg) {
  Pose6d r;
  r << msg.left_pose().x(), msg.left_pose().y(), msg.left_pose().theta(), msg.right_pose().x(),
      msg.right_pose().y(), msg.right_pose().theta();
  return r;
}

void fill_command(const Pose6d& v, actuation::DualGripperCommand* cmd) {
  actuation::Planar l, r;
  l.x(v(0));
  l.y(v(1));
  l.theta(v(2));
  r.x(v(3));
  r.y(v(4));
  r.theta(v(5));
  cmd->left(l);
  cmd->right(r);
}

Eigen::VectorXd vector_from(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::vector<double> to_std(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::MatrixXd matrix_from_msg(const estimation::InteractionMatrix& msg) {
  const auto rows = static_cast<Eigen::Index>(msg.rows()), cols = static_cast<Eigen::Index>(msg.cols());
  if (!msg.valid() || rows == 0 || cols == 0 || msg.data().size() != static_cast<std::size_t>(rows * cols)) return {};
  Eigen::MatrixXd L(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j) L(i, j) = msg.data()[static_cast<std::size_t>(i * cols + j)];
  if (!L.allFinite()) return {};
  return L;
}

}  // namespace pliant::dlo
