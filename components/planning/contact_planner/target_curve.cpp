#include "planning/contact_planner/target_curve.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pliant::contact_planner {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
double wrap01(double s) { return s - std::floor(s); }

// Proper intersection of segments ab and cd (touching at an end point counts).
bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}
}  // namespace

TargetCurve TargetCurve::Ellipse(double a, double b) {
  if (!(a > 0 && b > 0 && std::isfinite(a) && std::isfinite(b)))
    throw std::invalid_argument("TargetCurve::Ellipse: semi-axes must be finite and > 0");
  TargetCurve c;
  c.kind_ = Kind::kEllipse;
  c.a_ = a;
  c.b_ = b;
  c.description_ = "ellipse a " + std::to_string(a) + " m, b " + std::to_string(b) + " m";
  return c;
}

TargetCurve TargetCurve::BSpline(const std::vector<Eigen::Vector2d>& control) {
  if (control.size() < 3) throw std::invalid_argument("TargetCurve::BSpline: needs >= 3 control points");
  for (std::size_t i = 0; i < control.size(); ++i)
    if (!control[i].allFinite())
      throw std::invalid_argument("TargetCurve::BSpline: control point " + std::to_string(i) + " is not finite");
  TargetCurve c;
  c.kind_ = Kind::kBSpline;
  c.ctrl_ = control;
  c.description_ = "periodic cubic B-spline, " + std::to_string(control.size()) + " control points";
  c.check_simple();
  return c;
}

TargetCurve TargetCurve::Polygon(const std::vector<Eigen::Vector2d>& vertices) {
  if (vertices.size() < 3) throw std::invalid_argument("TargetCurve::Polygon: needs >= 3 vertices");
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite())
      throw std::invalid_argument("TargetCurve::Polygon: vertex " + std::to_string(i) + " is not finite");
    if ((vertices[i] - vertices[(i + 1) % vertices.size()]).norm() < 1e-9)
      throw std::invalid_argument("TargetCurve::Polygon: vertices " + std::to_string(i) + " and " +
                                  std::to_string((i + 1) % vertices.size()) + " coincide");
  }
  std::vector<Eigen::Vector2d> ctrl;
  for (const auto& v : vertices) ctrl.insert(ctrl.end(), 3, v);  // tripled: the spline is the polygon
  TargetCurve c;
  c.kind_ = Kind::kBSpline;
  c.ctrl_ = std::move(ctrl);
  c.polygon_ = vertices;
  c.description_ = "polygon B-spline, " + std::to_string(vertices.size()) + " vertices";
  c.check_simple();
  return c;
}

TargetCurve TargetCurve::Diamond(double a) {
  if (!(a > 0 && std::isfinite(a))) throw std::invalid_argument("TargetCurve::Diamond: a must be finite and > 0");
  TargetCurve c = Polygon({{a, 0.0}, {0.0, a}, {-a, 0.0}, {0.0, -a}});
  c.description_ = "diamond B-spline, vertices at " + std::to_string(a) + " m";
  return c;
}

TargetCurve TargetCurve::FromContourFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the contour file");
  std::vector<Eigen::Vector2d> pts;
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ls(line);
    double x, y;
    if (!(ls >> x)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      throw std::runtime_error(path + ":" + std::to_string(no) + ": expected 'x y' in metres, got '" + line + "'");
    }
    std::string rest;
    if (!(ls >> y) || (ls >> rest) || !std::isfinite(x) || !std::isfinite(y))
      throw std::runtime_error(path + ":" + std::to_string(no) + ": expected 'x y' in metres, got '" + line + "'");
    pts.emplace_back(x, y);
  }
  if (pts.size() < 4) throw std::runtime_error(path + ": a closed contour needs >= 3 points plus the closing one");
  if ((pts.front() - pts.back()).norm() > 1e-6)
    throw std::runtime_error(path + ": the contour does not close (last point " + std::to_string(pts.back().x()) + " " +
                             std::to_string(pts.back().y()) + " != first; repeat the first point at the end)");
  pts.pop_back();
  try {
    TargetCurve c = Polygon(pts);
    c.description_ = "contour " + path + " (" + std::to_string(pts.size()) + " points)";
    return c;
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

TargetCurve TargetCurve::Named(const std::string& kind, double a, double b, double diamond_a, const std::string& file) {
  if (kind == "ellipse") return Ellipse(a, b);
  if (kind == "diamond") return Diamond(diamond_a);
  if (kind == "file") return FromContourFile(file);
  throw std::invalid_argument("target must be ellipse, diamond or file, got '" + kind + "'");
}

Eigen::Vector2d TargetCurve::point(double s) const {
  s = wrap01(s);
  if (kind_ == Kind::kEllipse) return {a_ * std::cos(kTwoPi * s), b_ * std::sin(kTwoPi * s)};
  const int n = static_cast<int>(ctrl_.size());
  const double u = s * n;
  const int i = std::min(static_cast<int>(u), n - 1);
  const double t = u - i, t2 = t * t, t3 = t2 * t;
  const auto& p0 = ctrl_[i];
  const auto& p1 = ctrl_[(i + 1) % n];
  const auto& p2 = ctrl_[(i + 2) % n];
  const auto& p3 = ctrl_[(i + 3) % n];
  return ((1 - t) * (1 - t) * (1 - t) * p0 + (3 * t3 - 6 * t2 + 4) * p1 + (-3 * t3 + 3 * t2 + 3 * t + 1) * p2 + t3 * p3) / 6.0;
}

Eigen::Vector2d TargetCurve::d1(double s) const {
  s = wrap01(s);
  if (kind_ == Kind::kEllipse) return kTwoPi * Eigen::Vector2d(-a_ * std::sin(kTwoPi * s), b_ * std::cos(kTwoPi * s));
  const int n = static_cast<int>(ctrl_.size());
  const double u = s * n;
  const int i = std::min(static_cast<int>(u), n - 1);
  const double t = u - i, t2 = t * t;
  const auto& p0 = ctrl_[i];
  const auto& p1 = ctrl_[(i + 1) % n];
  const auto& p2 = ctrl_[(i + 2) % n];
  const auto& p3 = ctrl_[(i + 3) % n];
  return n * (-(1 - t) * (1 - t) * p0 + (3 * t2 - 4 * t) * p1 + (-3 * t2 + 2 * t + 1) * p2 + t2 * p3) / 2.0;
}

Eigen::Vector2d TargetCurve::d2(double s) const {
  s = wrap01(s);
  if (kind_ == Kind::kEllipse)
    return -kTwoPi * kTwoPi * Eigen::Vector2d(a_ * std::cos(kTwoPi * s), b_ * std::sin(kTwoPi * s));
  const int n = static_cast<int>(ctrl_.size());
  const double u = s * n;
  const int i = std::min(static_cast<int>(u), n - 1);
  const double t = u - i;
  const auto& p0 = ctrl_[i];
  const auto& p1 = ctrl_[(i + 1) % n];
  const auto& p2 = ctrl_[(i + 2) % n];
  const auto& p3 = ctrl_[(i + 3) % n];
  return double(n) * n * ((1 - t) * p0 + (3 * t - 2) * p1 + (1 - 3 * t) * p2 + t * p3);
}

std::vector<Eigen::Vector2d> TargetCurve::sample(int n) const {
  std::vector<Eigen::Vector2d> out;
  out.reserve(n);
  for (int k = 0; k < n; ++k) out.push_back(point(double(k) / n));
  return out;
}

double TargetCurve::area() const {
  if (kind_ == Kind::kEllipse) return M_PI * a_ * b_;
  const auto pts = polygon_.empty() ? sample(64 * static_cast<int>(ctrl_.size())) : polygon_;
  double a = 0.0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const auto& p = pts[k];
    const auto& q = pts[(k + 1) % pts.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

void TargetCurve::check_simple() const {
  const auto pts = polygon_.empty() ? sample(16 * static_cast<int>(ctrl_.size())) : polygon_;
  const std::size_t n = pts.size();
  if (std::abs(area()) < 1e-12) throw std::invalid_argument("target curve encloses no area (degenerate)");
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing segment
      if (segments_cross(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]))
        throw std::invalid_argument("target curve intersects itself (segments " + std::to_string(i) + " and " +
                                    std::to_string(j) + " of its " + std::to_string(n) + "-gon)");
    }
}

FootPoint foot_point(const TargetCurve& curve, const Eigen::Vector2d& p, int samples) {
  if (samples < 8) throw std::invalid_argument("foot_point: samples must be >= 8");
  if (!p.allFinite()) throw std::invalid_argument("foot_point: the point is not finite");
  auto f = [&](double s) { return (curve.point(s) - p).squaredNorm(); };
  int best = 0;
  double fbest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < samples; ++k) {
    const double v = f(double(k) / samples);
    if (v < fbest) {
      fbest = v;
      best = k;
    }
  }
  // Brent's method (golden section + parabolic steps) on [s_best - 1/N, s_best + 1/N].
  const double h = 1.0 / samples;
  double a = (best - 1) * h, b = (best + 1) * h;
  const double cgold = 0.3819660112501051, tol = 1e-13;
  double x = best * h, w = x, v = x, fx = fbest, fw = fx, fv = fx, d = 0.0, e = 0.0;
  for (int it = 0; it < 200; ++it) {
    const double xm = 0.5 * (a + b), tol1 = tol * std::abs(x) + 1e-15, tol2 = 2.0 * tol1;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    if (std::abs(e) > tol1) {
      double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw), pp = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0) pp = -pp;
      q = std::abs(q);
      const double etemp = e;
      e = d;
      if (std::abs(pp) >= std::abs(0.5 * q * etemp) || pp <= q * (a - x) || pp >= q * (b - x)) {
        e = (x >= xm) ? a - x : b - x;
        d = cgold * e;
      } else {
        d = pp / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = std::copysign(tol1, xm - x);
      }
    } else {
      e = (x >= xm) ? a - x : b - x;
      d = cgold * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + std::copysign(tol1, d);
    const double fu = f(u);
    if (fu <= fx) {
      if (u >= x) a = x; else b = x;
      v = w; fv = fw; w = x; fw = fx; x = u; fx = fu;
    } else {
      if (u < x) a = u; else b = u;
      if (fu <= fw || w == x) {
        v = w; fv = fw; w = u; fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u; fv = fu;
      }
    }
  }
  FootPoint fp;
  fp.sigma = wrap01(x);
  fp.point = curve.point(fp.sigma);
  fp.distance = std::sqrt(fx);
  return fp;
}

std::vector<TargetCurve::Corner> TargetCurve::corners(double min_turn) const {
  if (!(min_turn > 0 && min_turn <= M_PI)) throw std::invalid_argument("TargetCurve::corners: min_turn must lie in (0, pi]");
  std::vector<Corner> out;
  const std::size_t v = polygon_.size();
  for (std::size_t k = 0; k < v; ++k) {
    const Eigen::Vector2d in = polygon_[k] - polygon_[(k + v - 1) % v], on = polygon_[(k + 1) % v] - polygon_[k];
    const double turn = std::abs(std::atan2(in.x() * on.y() - in.y() * on.x(), in.dot(on)));
    // Vertex k is control points 3k..3k+2: the span starting at 3k passes through it at t = 0.
    if (turn >= min_turn) out.push_back({double(k) / double(v), turn});
  }
  return out;
}

bool PlanOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (samples < 8) return fail("samples must be >= 8");
  if (!(corner_angle > 0 && corner_angle <= M_PI)) return fail("corner_angle must lie in (0, pi] rad");
  return true;
}

std::vector<FootPoint> plan_contacts(const TargetCurve& curve, const std::vector<Eigen::Vector2d>& contacts, const PlanOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("plan_contacts: " + why);
  std::vector<FootPoint> out;
  out.reserve(contacts.size());
  for (const auto& p : contacts) out.push_back(foot_point(curve, p, options.samples));
  if (!options.corners) return out;
  const auto corners = curve.corners(options.corner_angle);
  if (corners.empty() || corners.size() > contacts.size()) return out;
  // Pi's increase when contact i takes corner c instead of its foot point.
  const std::size_t n = contacts.size();
  std::vector<bool> contact_used(n, false), corner_done(corners.size(), false);
  for (std::size_t round = 0; round < corners.size(); ++round) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t bi = 0, bc = 0;
    for (std::size_t c = 0; c < corners.size(); ++c) {
      if (corner_done[c]) continue;
      const Eigen::Vector2d q = curve.point(corners[c].sigma);
      for (std::size_t i = 0; i < n; ++i) {
        if (contact_used[i]) continue;
        const double inc = (contacts[i] - q).squaredNorm() - out[i].distance * out[i].distance;
        if (inc < best - 1e-15) best = inc, bi = i, bc = c;  // ties (within 1e-15 m^2): first corner, lower index
      }
    }
    contact_used[bi] = corner_done[bc] = true;
    out[bi].sigma = corners[bc].sigma;
    out[bi].point = curve.point(corners[bc].sigma);
    out[bi].distance = (contacts[bi] - out[bi].point).norm();
  }
  return out;
}

}  // namespace pliant::contact_planner
