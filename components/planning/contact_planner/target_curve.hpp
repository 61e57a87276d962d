#pragma once
// Closed target curves c(sigma), sigma in [0, 1) periodic (seed 000 ch. II-IV: the desired
// boundary of the shape-control task), and the foot-point planner of ch. III (eqs. 3.7-3.9).
// Pure Eigen, no DDS. docs/dough.md.
//
// Curves:
//   Ellipse(a, b)          c = (a cos 2 pi s, b sin 2 pi s)            (ch. III target (i))
//   Diamond(a)             vertices (a,0), (0,a), (-a,0), (0,-a) as a periodic uniform cubic
//                          B-spline with every vertex tripled: the curve is exactly the
//                          polygon (area 2 a^2; a = 0.05 m gives 0.005 m^2, target (ii))
//   Polygon(vertices)      any closed polygon the same way (a contour file's points)
//   BSpline(control)       periodic uniform cubic B-spline through its control polygon
// A curve is refused (std::invalid_argument) when it is degenerate or self-intersecting
// (checked on 64 samples per span). The planner's contour file must close (its last point
// repeats the first, within 1 um), else it is refused too.
//
// Thread-safety: a TargetCurve is an immutable value.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pliant::contact_planner {

class TargetCurve {
 public:
  static TargetCurve Ellipse(double a, double b);
  static TargetCurve Diamond(double a);
  static TargetCurve Polygon(const std::vector<Eigen::Vector2d>& vertices);
  static TargetCurve BSpline(const std::vector<Eigen::Vector2d>& control);
  /// A contour file: one "x y" (m) per line, '#' comments and blank lines ignored, the last
  /// point equal to the first (the curve is closed). Throws std::runtime_error naming
  /// path:line for a malformed line, or the reason (not closed, self-intersecting, ...).
  static TargetCurve FromContourFile(const std::string& path);

  /// The deployments' targets by name: "ellipse" (semi-axes a, b), "diamond" (vertices at
  /// diamond_a), "file" (FromContourFile(file)). Throws std::invalid_argument for another name.
  static TargetCurve Named(const std::string& kind, double a, double b, double diamond_a, const std::string& file);

  /// c(s), c'(s) = dc/ds, c''(s); s is taken modulo 1.
  Eigen::Vector2d point(double s) const;
  Eigen::Vector2d d1(double s) const;
  Eigen::Vector2d d2(double s) const;
  /// n samples at s = k / n.
  std::vector<Eigen::Vector2d> sample(int n) const;
  /// Signed area (m^2, > 0 anticlockwise); exact for ellipses and polygons.
  double area() const;
  /// The curve's corners: the parameters s = k / V of a polygon target's vertices (Polygon,
  /// Diamond, contour file) whose tangent turns by at least min_turn (rad, in (0, pi]) there,
  /// with that turn, in vertex order. Smooth curves (Ellipse, BSpline) have none.
  struct Corner {
    double sigma = 0.0;
    double turn = 0.0;  // rad, |exterior angle|
  };
  std::vector<Corner> corners(double min_turn) const;
  const std::string& description() const { return description_; }

 private:
  enum class Kind { kEllipse, kBSpline };
  TargetCurve() = default;
  void check_simple() const;
  Kind kind_ = Kind::kEllipse;
  double a_ = 0.0, b_ = 0.0;
  std::vector<Eigen::Vector2d> ctrl_;
  std::vector<Eigen::Vector2d> polygon_;  // exact polygon (Polygon / Diamond), else empty
  std::string description_;
};

struct FootPoint {
  double sigma = 0.0;         // in [0, 1)
  Eigen::Vector2d point;      // c(sigma), m
  double distance = 0.0;      // |p - c(sigma)|, m
};

/// The point of the curve closest to p (eq. 3.9 for one contact with W = I): global
/// sampling at `samples` parameters, then Brent's method on the bracket of the best sample
/// (|d sigma| <= 1e-12). Throws std::invalid_argument for samples < 8 or a non-finite p.
FootPoint foot_point(const TargetCurve& curve, const Eigen::Vector2d& p, int samples = 1024);

struct PlanOptions {
  int samples = 1024;  // global sampling of each foot point (>= 8)
  // Corner constraint (ours, docs/dough.md "Planner"): every corner of the target whose turn is
  // at least corner_angle carries a contact. A convex corner is never a foot point of a point
  // inside the curve (along the curve the distance has a local maximum there), so the seed's
  // unconstrained Pi leaves every corner to the free dough between two contacts, which cuts it
  // (the diamond's area error does not fall with n). false = the seed's Pi alone.
  bool corners = true;
  double corner_angle = 30.0 * 3.14159265358979323846 / 180.0;  // rad, in (0, pi]
  bool IsValid(std::string* why = nullptr) const;
};

/// Desired contact parameters for contacts p_i (eqs. 3.7-3.8 with W_i = I). Unconstrained, Pi
/// separates over i and each sigma_i is the foot point of p_i. With options.corners, Pi is
/// minimised subject to every corner being some contact's sigma_i: each corner goes to the
/// contact that raises Pi least by moving there, |p_i - c(corner)|^2 - |p_i - foot_i|^2
/// (greedy over all corner-contact pairs, smallest increase first, ties to the lower contact
/// index; one contact per corner; the exact constrained minimum whenever the corners' cheapest
/// contacts are distinct, as for the diamond from the circle with n >= 8). Skipped, leaving
/// the foot points, when the curve has more such corners than there are contacts. Each result
/// is the contact's target; `distance` is |p_i - c(sigma_i)|. Throws std::invalid_argument for
/// invalid options or a non-finite contact. Returns one per contact.
std::vector<FootPoint> plan_contacts(const TargetCurve& curve, const std::vector<Eigen::Vector2d>& contacts,
                                     const PlanOptions& options = {});

}  // namespace pliant::contact_planner
