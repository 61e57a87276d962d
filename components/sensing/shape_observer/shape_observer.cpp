#include "sensing/shape_observer/shape_observer.hpp"

#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace pliant::shape_observer {

namespace {
bool fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}
constexpr double kDeg = M_PI / 180.0;

// Bilinear grey level at (x, y), clamped to the image.
double sample(const cv::Mat& g, double x, double y) {
  x = std::clamp(x, 0.0, g.cols - 1.001);
  y = std::clamp(y, 0.0, g.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const auto* r0 = g.ptr<std::uint8_t>(y0);
  const auto* r1 = g.ptr<std::uint8_t>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}
}  // namespace

bool CameraSpec::IsValid(std::string* why) const {
  if (width < 16 || height < 16) return fail(why, "camera width and height must be >= 16 px");
  if (!(focal_px > 0) || !std::isfinite(focal_px)) return fail(why, "camera focal_px must be finite and > 0");
  for (double v : position)
    if (!std::isfinite(v)) return fail(why, "camera position must be finite");
  if (!(position[2] > 0)) return fail(why, "camera position z (height over the table) must be > 0");
  for (double v : rpy_deg)
    if (!(std::abs(v) < 45.0)) return fail(why, "camera roll/pitch/yaw must lie within +-45 deg");
  return true;
}

Eigen::Matrix3d CameraSpec::plane_homography() const {
  const double ccx = cx >= 0 ? cx : 0.5 * (width - 1), ccy = cy >= 0 ? cy : 0.5 * (height - 1);
  Eigen::Matrix3d K;
  K << focal_px, 0, ccx, 0, focal_px, ccy, 0, 0, 1;
  Eigen::Matrix3d nominal;  // columns: camera axes in the object frame (looking down)
  nominal << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy_deg[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy_deg[1] * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy_deg[0] * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            nominal;
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d C(position[0], position[1], position[2]);
  Eigen::Matrix3d M;
  M.col(0) = Rt.col(0);
  M.col(1) = Rt.col(1);
  M.col(2) = -Rt * C;
  return K * M;
}

bool ObserverOptions::IsValid(std::string* why) const {
  if (samples < 8) return fail(why, "samples must be >= 8");
  if (!(min_area_px >= 1)) return fail(why, "min_area_px must be >= 1");
  if (!(profile_half_px >= 1 && profile_half_px <= 20)) return fail(why, "profile_half_px must lie in [1, 20]");
  if (normal_span < 1 || normal_span > 20) return fail(why, "normal_span must lie in [1, 20]");
  if (!(min_contrast > 0)) return fail(why, "min_contrast must be > 0");
  if (foot_point_samples < 8) return fail(why, "foot_point_samples must be >= 8");
  return true;
}

ShapeObserver::ShapeObserver(const CameraSpec& camera, const ObserverOptions& options) : cam_(camera), opt_(options) {
  std::string why;
  if (!cam_.IsValid(&why) || !opt_.IsValid(&why)) throw std::invalid_argument("shape_observer: " + why);
  h_inv_ = cam_.plane_homography().inverse();
}

Eigen::Vector2d ShapeObserver::to_plane(const Eigen::Vector2d& px) const {
  const Eigen::Vector3d p = h_inv_ * Eigen::Vector3d(px.x(), px.y(), 1.0);
  return p.head<2>() / p.z();
}

double polygon_area(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0.0;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const auto& p = poly[k];
    const auto& q = poly[(k + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

std::vector<Eigen::Vector2d> resample_closed(const std::vector<Eigen::Vector2d>& poly, int n) {
  if (n < 3 || poly.size() < 3) throw std::invalid_argument("resample_closed: needs >= 3 points in and out");
  const std::size_t m = poly.size();
  std::vector<double> s(m + 1, 0.0);
  for (std::size_t k = 0; k < m; ++k) s[k + 1] = s[k] + (poly[(k + 1) % m] - poly[k]).norm();
  const double total = s[m];
  if (!(total > 0)) throw std::invalid_argument("resample_closed: polygon of zero length");
  std::vector<Eigen::Vector2d> out;
  out.reserve(n);
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    const double t = total * i / n;
    while (k + 1 < m && s[k + 1] <= t) ++k;
    const double seg = s[k + 1] - s[k];
    const double u = seg > 0 ? (t - s[k]) / seg : 0.0;
    out.push_back(poly[k] + u * (poly[(k + 1) % m] - poly[k]));
  }
  return out;
}

GreyClasses otsu_classes(const cv::Mat& grey) {
  if (grey.empty() || grey.type() != CV_8UC1) throw std::invalid_argument("otsu_classes: needs a non-empty mono8 image");
  // Four interleaved histograms: consecutive equal pixels do not wait on each other's count.
  std::array<std::array<std::uint32_t, 256>, 4> part{};
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* r = grey.ptr<std::uint8_t>(y);
    int x = 0;
    for (; x + 4 <= grey.cols; x += 4) {
      ++part[0][r[x]];
      ++part[1][r[x + 1]];
      ++part[2][r[x + 2]];
      ++part[3][r[x + 3]];
    }
    for (; x < grey.cols; ++x) ++part[0][r[x]];
  }
  std::array<double, 256> h{};
  for (int i = 0; i < 256; ++i) h[i] = double(part[0][i]) + part[1][i] + part[2][i] + part[3][i];
  // Otsu: the level maximising the between-class variance q1 q2 (mu1 - mu2)^2 over the
  // normalised histogram, the dark class being <= the level; the first maximum wins, levels
  // where either class is (almost) empty are skipped. Pinned against cv::threshold's OTSU.
  const double scale = 1.0 / (double(grey.rows) * grey.cols);
  double mu = 0.0;
  for (int i = 0; i < 256; ++i) mu += i * h[i];
  mu *= scale;
  double q1 = 0.0, mu1 = 0.0, best_sigma = 0.0;
  int best = 0;
  for (int i = 0; i < 256; ++i) {
    const double p = h[i] * scale;
    mu1 *= q1;
    q1 += p;
    const double q2 = 1.0 - q1;
    if (std::min(q1, q2) < FLT_EPSILON || std::max(q1, q2) > 1.0 - FLT_EPSILON) continue;
    mu1 = (mu1 + i * p) / q1;
    const double mu2 = (mu - q1 * mu1) / q2;
    const double sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
    if (sigma > best_sigma) best_sigma = sigma, best = i;
  }
  GreyClasses c;
  c.threshold = best;
  double n0 = 0, s0 = 0, n1 = 0, s1 = 0;
  for (int i = 0; i < 256; ++i) (i <= best ? n0 : n1) += h[i], (i <= best ? s0 : s1) += i * h[i];
  c.dark_mean = n0 > 0 ? s0 / n0 : 0.0;
  c.bright_mean = n1 > 0 ? s1 / n1 : 0.0;
  return c;
}

double dissimilarity(const contact_planner::TargetCurve& curve, const std::vector<Eigen::Vector2d>& points,
                     int foot_point_samples) {
  if (points.empty()) return std::numeric_limits<double>::quiet_NaN();
  double d2 = 0.0;
  for (const auto& p : points) {
    const double d = contact_planner::foot_point(curve, p, foot_point_samples).distance;
    d2 += d * d;
  }
  return std::sqrt(d2 / points.size());
}

Observation ShapeObserver::observe(const cv::Mat& frame, const contact_planner::TargetCurve* target) const {
  Observation o;
  o.dissimilarity = std::numeric_limits<double>::quiet_NaN();
  if (frame.empty() || (frame.type() != CV_8UC1 && frame.type() != CV_8UC3)) {
    o.reason = "frame is empty or neither mono8 nor bgr8";
    return o;
  }
  if (frame.cols != cam_.width || frame.rows != cam_.height) {
    o.reason = "frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ", the camera's specification " +
               std::to_string(cam_.width) + "x" + std::to_string(cam_.height);
    return o;
  }
  cv::Mat grey;
  if (frame.channels() == 3)
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  else
    grey = frame;
  // One histogram pass gives Otsu's threshold and both classes' means (cv::threshold's OTSU
  // pass plus two masked cv::mean passes and a 255 - mask image cost 5-6 ms per frame here);
  // the mask is then a plain threshold at that level (bright: grey > threshold).
  const GreyClasses classes = otsu_classes(grey);
  o.threshold = classes.threshold;
  const double bright = classes.bright_mean, dark = classes.dark_mean;
  // The mask by hand (cv::threshold's THRESH_BINARY: 255 where grey > threshold): OpenCV
  // splits a frame this size over its thread pool, and on a loaded 2-core machine waiting for
  // the pool's threads cost more than the pass (observer 9.1 -> 5.5 ms per frame with
  // OPENCV_FOR_THREADS_NUM=1 at load 7.5, docs/dough.md "Speed").
  cv::Mat mask(grey.size(), CV_8UC1);
  const int level = classes.threshold;
  for (int y = 0; y < grey.rows; ++y) {
    const std::uint8_t* g = grey.ptr<std::uint8_t>(y);
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) m[x] = g[x] > level ? 255 : 0;
  }
  if (!(bright - dark >= opt_.min_contrast)) {
    o.reason = "no dough in view: the frame's two grey classes differ by " + std::to_string(static_cast<int>(bright - dark)) +
               " DN (< min_contrast " + std::to_string(static_cast<int>(opt_.min_contrast)) + ")";
    return o;
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  int best = -1;
  double best_area = 0.0;
  for (int i = 0; i < static_cast<int>(contours.size()); ++i) {
    const double a = std::abs(cv::contourArea(contours[i]));
    if (a > best_area) best_area = a, best = i;
  }
  if (best < 0 || best_area < opt_.min_area_px) {
    o.reason = "no bright region of at least " + std::to_string(static_cast<int>(opt_.min_area_px)) + " px (largest " +
               std::to_string(static_cast<int>(best_area)) + " px)";
    return o;
  }
  const auto& c = contours[best];
  for (const auto& p : c)
    if (p.x <= 0 || p.y <= 0 || p.x >= grey.cols - 1 || p.y >= grey.rows - 1) {
      o.reason = "the dough touches the image border: not entirely in view";
      return o;
    }
  const int m = static_cast<int>(c.size());
  o.edge_points = m;
  double signed2 = 0.0;  // orientation of the pixel contour in (x, y)
  for (int k = 0; k < m; ++k) signed2 += double(c[k].x) * c[(k + 1) % m].y - double(c[(k + 1) % m].x) * c[k].y;
  const double orient = signed2 >= 0 ? 1.0 : -1.0;
  const double h = opt_.profile_half_px, step = 0.125;
  std::vector<Eigen::Vector2d> edge;
  edge.reserve(m);
  for (int k = 0; k < m; ++k) {
    const int s = std::min(opt_.normal_span, m / 4);
    const Eigen::Vector2d a(c[(k - s + m) % m].x, c[(k - s + m) % m].y), b(c[(k + s) % m].x, c[(k + s) % m].y);
    const Eigen::Vector2d p(c[k].x, c[k].y);
    Eigen::Vector2d t = b - a;
    if (t.norm() < 1e-9) {
      edge.push_back(p);
      ++o.unrefined;
      continue;
    }
    t.normalize();
    const Eigen::Vector2d n = orient * Eigen::Vector2d(t.y(), -t.x());  // outward
    const double in = 0.5 * (sample(grey, p.x() - h * n.x(), p.y() - h * n.y()) +
                             sample(grey, p.x() - (h - 0.5) * n.x(), p.y() - (h - 0.5) * n.y()));
    const double out = 0.5 * (sample(grey, p.x() + h * n.x(), p.y() + h * n.y()) +
                              sample(grey, p.x() + (h - 0.5) * n.x(), p.y() + (h - 0.5) * n.y()));
    const double mid = 0.5 * (in + out);
    bool found = false;
    double best_t = 0.0, best_abs = 1e300;
    double prev = sample(grey, p.x() - (h - 1.0) * n.x(), p.y() - (h - 1.0) * n.y()) - mid;
    for (double u = -(h - 1.0) + step; u <= h - 1.0 + 1e-9; u += step) {
      const double cur = sample(grey, p.x() + u * n.x(), p.y() + u * n.y()) - mid;
      if ((prev > 0) != (cur > 0) && in > out) {
        const double tc = u - step + step * prev / (prev - cur);
        if (std::abs(tc) < best_abs) best_abs = std::abs(tc), best_t = tc, found = true;
      }
      prev = cur;
    }
    if (!found) ++o.unrefined;
    edge.push_back(p + best_t * n);
  }
  std::vector<Eigen::Vector2d> plane(edge.size());
  for (std::size_t k = 0; k < edge.size(); ++k) plane[k] = to_plane(edge[k]);
  double a = polygon_area(plane);
  if (a < 0) {
    std::reverse(plane.begin(), plane.end());
    a = -a;
  }
  o.area = a;
  o.contour = resample_closed(plane, opt_.samples);
  if (target) o.dissimilarity = dissimilarity(*target, o.contour, opt_.foot_point_samples);
  o.ok = true;
  return o;
}

}  // namespace pliant::shape_observer
