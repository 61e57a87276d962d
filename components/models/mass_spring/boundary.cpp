#include "models/mass_spring/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pliant::mass_spring {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

double wrap_2pi(double angle) {
  double a = std::fmod(angle, kTwoPi);
  if (a < 0) a += kTwoPi;
  if (a >= kTwoPi) a = 0.0;
  return a;
}

Boundary Boundary::Circle(double radius) {
  if (!(radius > 0) || !std::isfinite(radius))
    throw std::invalid_argument("Boundary::Circle: radius must be finite and > 0, got " + std::to_string(radius));
  Boundary b;
  b.kind_ = Kind::kCircle;
  b.a_ = b.b_ = radius;
  return b;
}

Boundary Boundary::Ellipse(double a, double b) {
  if (!(a > 0) || !(b > 0) || !std::isfinite(a) || !std::isfinite(b))
    throw std::invalid_argument("Boundary::Ellipse: semi-axes must be finite and > 0");
  Boundary e;
  e.kind_ = Kind::kEllipse;
  e.a_ = a;
  e.b_ = b;
  return e;
}

Boundary Boundary::Polygon(const std::vector<Eigen::Vector2d>& vertices) {
  if (vertices.size() < 3) throw std::invalid_argument("Boundary::Polygon: needs >= 3 vertices");
  for (const auto& v : vertices)
    if (!v.allFinite() || v.norm() <= 0.0)
      throw std::invalid_argument("Boundary::Polygon: vertices must be finite and differ from the origin");
  // Star-shaped about the origin, anticlockwise: every edge sees the origin on its left and
  // the polar angles increase monotonically once around.
  double total = 0.0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const auto& p = vertices[i];
    const auto& q = vertices[(i + 1) % vertices.size()];
    if (cross(p, q) <= 0.0)
      throw std::invalid_argument("Boundary::Polygon: not star-shaped about the origin / not anticlockwise at edge " +
                                  std::to_string(i));
    total += std::atan2(cross(p, q), p.dot(q));
  }
  if (std::abs(total - kTwoPi) > 1e-9) throw std::invalid_argument("Boundary::Polygon: does not wind once around the origin");
  Boundary b;
  b.kind_ = Kind::kPolygon;
  // Rotate so that the vertex with the smallest polar angle comes first.
  std::size_t first = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (wrap_2pi(std::atan2(vertices[i].y(), vertices[i].x())) <
        wrap_2pi(std::atan2(vertices[first].y(), vertices[first].x())))
      first = i;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    b.vertices_.push_back(vertices[(first + i) % vertices.size()]);
    b.vertex_angles_.push_back(wrap_2pi(std::atan2(b.vertices_.back().y(), b.vertices_.back().x())));
  }
  return b;
}

double Boundary::radius(double phi) const {
  double dr;
  return radius_and_derivative(phi, &dr);
}

double Boundary::radius_derivative(double phi) const {
  double dr;
  radius_and_derivative(phi, &dr);
  return dr;
}

double Boundary::radius_and_derivative(double phi, double* dr) const {
  switch (kind_) {
    case Kind::kCircle:
      *dr = 0.0;
      return a_;
    case Kind::kEllipse: {
      const double c = std::cos(phi), s = std::sin(phi);
      const double q = b_ * b_ * c * c + a_ * a_ * s * s;
      *dr = -0.5 * a_ * b_ * std::pow(q, -1.5) * (2.0 * (a_ * a_ - b_ * b_) * s * c);
      return a_ * b_ / std::sqrt(q);
    }
    case Kind::kPolygon: {
      const double t = wrap_2pi(phi);
      // Edge i spans [angle_i, angle_{i+1}); the last edge wraps.
      auto it = std::upper_bound(vertex_angles_.begin(), vertex_angles_.end(), t);
      const std::size_t n = vertices_.size();
      const std::size_t i = it == vertex_angles_.begin() ? n - 1 : static_cast<std::size_t>(it - vertex_angles_.begin()) - 1;
      const Eigen::Vector2d& p = vertices_[i];
      const Eigen::Vector2d e = vertices_[(i + 1) % n] - p;
      const Eigen::Vector2d d(std::cos(t), std::sin(t)), dd(-std::sin(t), std::cos(t));
      // Ray r d meets p + u e: r = cross(p, e) / cross(d, e).
      const double num = cross(p, e), den = cross(d, e);
      *dr = -num * cross(dd, e) / (den * den);
      return num / den;
    }
  }
  *dr = 0.0;
  return 0.0;
}

Eigen::Vector2d Boundary::point(double phi) const { return radius(phi) * Eigen::Vector2d(std::cos(phi), std::sin(phi)); }

Eigen::Vector2d Boundary::inner_normal(double phi) const {
  const double r = radius(phi), dr = radius_derivative(phi);
  const Eigen::Vector2d radial(std::cos(phi), std::sin(phi)), tangential(-std::sin(phi), std::cos(phi));
  const Eigen::Vector2d tangent = dr * radial + r * tangential;  // anticlockwise
  // Inner normal: the tangent turned by +90 degrees.
  return Eigen::Vector2d(-tangent.y(), tangent.x()).normalized();
}

double Boundary::area() const {
  switch (kind_) {
    case Kind::kCircle:
    case Kind::kEllipse:
      return M_PI * a_ * b_;
    case Kind::kPolygon: {
      double s = 0.0;
      for (std::size_t i = 0; i < vertices_.size(); ++i) s += cross(vertices_[i], vertices_[(i + 1) % vertices_.size()]);
      return 0.5 * s;
    }
  }
  return 0.0;
}

}  // namespace pliant::mass_spring
