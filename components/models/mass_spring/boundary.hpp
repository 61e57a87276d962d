#pragma once
// Closed planar boundaries that are star-shaped about the origin, described by their polar
// radius r(phi) (m) at polar angle phi (rad, anticlockwise from x). The mesh generator
// (mesh.hpp) builds rings on this parameterisation, and a contact "at angle theta"
// (seed 000 ch. V, eq. 5.3) is the boundary point at polar angle theta. Pure Eigen, no DDS.
//
// Thread-safety: a Boundary is an immutable value after construction.

#include <Eigen/Core>

#include <vector>

namespace pliant::mass_spring {

class Boundary {
 public:
  /// Circle of radius r > 0 (m). Throws std::invalid_argument otherwise.
  static Boundary Circle(double radius);
  /// Axis-aligned ellipse with semi-axes a (along x) and b (along y) > 0 (m).
  static Boundary Ellipse(double a, double b);
  /// Closed polygon (vertices in m, anticlockwise, >= 3, star-shaped about the origin: every
  /// ray from the origin crosses it once). Throws std::invalid_argument when the vertices are
  /// fewer than 3, not finite, or the polygon is not star-shaped about the origin.
  static Boundary Polygon(const std::vector<Eigen::Vector2d>& vertices);

  /// Polar radius r(phi) > 0 (m); phi any real (wrapped).
  double radius(double phi) const;
  /// dr/dphi (m/rad), analytic (polygons: of the edge that starts at or before phi).
  double radius_derivative(double phi) const;
  /// Boundary point r(phi) (cos phi, sin phi) (m).
  Eigen::Vector2d point(double phi) const;
  /// Unit inner normal at polar angle phi (points into the object).
  Eigen::Vector2d inner_normal(double phi) const;
  /// Enclosed area (m^2).
  double area() const;

 private:
  double radius_and_derivative(double phi, double* dr) const;
  enum class Kind { kCircle, kEllipse, kPolygon };
  Kind kind_ = Kind::kCircle;
  double a_ = 0.0, b_ = 0.0;
  std::vector<Eigen::Vector2d> vertices_;
  std::vector<double> vertex_angles_;  // polar angles of the vertices in [0, 2 pi), increasing (rotated order)
};

/// Wraps an angle into [0, 2 pi).
double wrap_2pi(double angle);

}  // namespace pliant::mass_spring
