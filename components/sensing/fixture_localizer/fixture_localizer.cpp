// Fixture localizer: calibration plate, pins, cable and contacts from one frame
// (fixture_localizer.hpp is the contract).
#include "sensing/fixture_localizer/fixture_localizer.hpp"

#include <fmt/format.h>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>

namespace pliant::sensing {

namespace {

constexpr double kPi = 3.14159265358979323846;

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

double cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }

// Intersection of the diagonals 0-2 and 1-3 of a quad: the projected centre of a square.
cv::Point2d quad_center(const std::vector<cv::Point2d>& q) {
  const cv::Point2d d1 = q[2] - q[0], d2 = q[3] - q[1];
  const double den = cross(d1, d2);
  if (std::abs(den) < 1e-12) return (q[0] + q[1] + q[2] + q[3]) * 0.25;
  const double s = cross(q[1] - q[0], d2) / den;
  return q[0] + d1 * s;
}

// Bilinear sample of a CV_8UC1 image; false outside.
bool sample(const cv::Mat& g, double x, double y, double* v) {
  if (!(x >= 0.0 && y >= 0.0 && x <= g.cols - 1.001 && y <= g.rows - 1.001)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = g.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = g.ptr<std::uint8_t>(y0 + 1);
  *v = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Plate design.

std::vector<double> default_marker_design() {
  return {0, -0.30, -0.21, 0.04, 1, 0.30, -0.21, 0.04, 2, 0.30, 0.21, 0.04, 3, -0.30, 0.21, 0.04};
}

std::vector<MarkerDesign> parse_marker_design(const std::vector<double>& flat) {
  if (flat.size() % 4 != 0)
    throw std::invalid_argument(
        fmt::format("markers: {} values, not a multiple of 4 (\"id x y side\" per marker)", flat.size()));
  std::vector<MarkerDesign> out;
  std::set<int> ids;
  for (std::size_t i = 0; i < flat.size(); i += 4) {
    const std::size_t k = i / 4;
    for (std::size_t j = 0; j < 4; ++j)
      if (!std::isfinite(flat[i + j]))
        throw std::invalid_argument(fmt::format("markers: entry {} has a non-finite value", k));
    const double id = flat[i];
    if (id < 0 || id > 49 || id != std::floor(id))
      throw std::invalid_argument(fmt::format("markers: entry {}: id {} is not an integer in 0..49 (DICT_4X4_50)", k, id));
    if (!ids.insert(static_cast<int>(id)).second)
      throw std::invalid_argument(fmt::format("markers: entry {}: id {} repeated", k, id));
    if (flat[i + 3] <= 0.0)
      throw std::invalid_argument(fmt::format("markers: entry {}: side {} m is not positive", k, flat[i + 3]));
    out.push_back({static_cast<int>(id), cv::Point2d(flat[i + 1], flat[i + 2]), flat[i + 3]});
  }
  if (out.size() < 3)
    throw std::invalid_argument(fmt::format("markers: {} markers, need at least 3 for a plane homography", out.size()));
  return out;
}

cv::Point2d marker_corner(const MarkerDesign& m, int k, int rot) {
  static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};
  const int j = ((k + rot) % 4 + 4) % 4;
  return {m.center.x + 0.5 * m.side * sx[j], m.center.y + 0.5 * m.side * sy[j]};
}

bool LocalizerOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (markers.size() < 3) return bad(fmt::format("markers: {} markers, need >= 3", markers.size()));
  if (expected_pins < -1 || expected_pins > 64) return bad(fmt::format("expected_pins {} not in -1..64", expected_pins));
  if (!(pin_radius_min > 0.0) || !(pin_radius_max > pin_radius_min) || !(pin_radius_max < 1.0))
    return bad(fmt::format("pin radius range [{}, {}] m: need 0 < min < max < 1", pin_radius_min, pin_radius_max));
  if (!(pin_height >= 0.0 && pin_height < 1.0)) return bad(fmt::format("pin_height {} m not in [0, 1)", pin_height));
  if (!(max_pin_residual_px > 0.0)) return bad(fmt::format("max_pin_residual_px {} not > 0", max_pin_residual_px));
  if (!(max_marker_rms_px > 0.0)) return bad(fmt::format("max_marker_rms_px {} not > 0", max_marker_rms_px));
  if (!(calibration_max_age_s >= 0.0)) return bad(fmt::format("calibration_max_age_s {} < 0", calibration_max_age_s));
  if (marker_period < 1) return bad(fmt::format("marker_period {} < 1", marker_period));
  if (!(contact_tolerance >= 0.0 && contact_tolerance < 0.05))
    return bad(fmt::format("contact_tolerance {} m not in [0, 0.05)", contact_tolerance));
  if (!(min_contact_length >= 0.0)) return bad(fmt::format("min_contact_length {} m < 0", min_contact_length));
  if (!(max_end_distance > 0.0)) return bad(fmt::format("max_end_distance {} m not > 0", max_end_distance));
  return contour.IsValid(why);
}

const char* to_string(ViewQuality q) {
  switch (q) {
    case ViewQuality::kOk: return "ok";
    case ViewQuality::kNoCalibration: return "no calibration";
    case ViewQuality::kPinOccluded: return "pin occluded";
    case ViewQuality::kCableNotFound: return "cable not found";
    case ViewQuality::kRejected: return "rejected";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// Circle fit.

CircleFit fit_circle(const std::vector<cv::Point2d>& pts) {
  CircleFit f;
  const std::size_t n = pts.size();
  if (n < 3) return f;
  // Kasa: x^2 + y^2 + D x + E y + F = 0, least squares on centred coordinates.
  cv::Point2d m(0, 0);
  for (const auto& p : pts) m += p;
  m *= 1.0 / static_cast<double>(n);
  cv::Matx33d A = cv::Matx33d::zeros();
  cv::Vec3d b(0, 0, 0);
  for (const auto& p : pts) {
    const double x = p.x - m.x, y = p.y - m.y, z = x * x + y * y;
    const cv::Vec3d r(x, y, 1.0);
    A += r * r.t();
    b += r * (-z);
  }
  cv::Vec3d sol;
  if (!cv::solve(A, b, sol, cv::DECOMP_CHOLESKY) && !cv::solve(A, b, sol, cv::DECOMP_SVD)) return f;
  double cx = -sol[0] / 2, cy = -sol[1] / 2;
  double r2 = cx * cx + cy * cy - sol[2];
  if (!(r2 > 0)) return f;
  double r = std::sqrt(r2);
  // Geometric Gauss-Newton on (cx, cy, r).
  for (int it = 0; it < 20; ++it) {
    cv::Matx33d JtJ = cv::Matx33d::zeros();
    cv::Vec3d Jtr(0, 0, 0);
    for (const auto& p : pts) {
      const double dx = p.x - m.x - cx, dy = p.y - m.y - cy, d = std::hypot(dx, dy);
      if (d < 1e-12) continue;
      const cv::Vec3d J(-dx / d, -dy / d, -1.0);
      const double res = d - r;
      JtJ += J * J.t();
      Jtr += J * res;
    }
    cv::Vec3d step;
    if (!cv::solve(JtJ, -Jtr, step, cv::DECOMP_CHOLESKY)) break;
    cx += step[0];
    cy += step[1];
    r += step[2];
    if (std::abs(step[0]) + std::abs(step[1]) + std::abs(step[2]) < 1e-9) break;
  }
  double ss = 0;
  for (const auto& p : pts) {
    const double res = std::hypot(p.x - m.x - cx, p.y - m.y - cy) - r;
    ss += res * res;
  }
  f.center = cv::Point2d(cx + m.x, cy + m.y);
  f.radius = r;
  f.rms = std::sqrt(ss / static_cast<double>(n));
  f.ok = std::isfinite(f.center.x) && std::isfinite(f.center.y) && std::isfinite(r) && r > 0;
  return f;
}

// ---------------------------------------------------------------------------------------------
// Contacts.

std::vector<PinContactEstimate> contacts_along(const std::vector<cv::Point2d>& cable_in,
                                               const std::vector<PinEstimate>& pins, double a, double tol,
                                               double min_length, double arc_offset) {
  std::vector<PinContactEstimate> out;
  // Densify to <= 0.5 mm steps so that short contacts are resolved whatever K is.
  std::vector<cv::Point2d> cable;
  std::vector<double> s;  // arc length of each point
  for (std::size_t i = 0; i < cable_in.size(); ++i) {
    if (i == 0) {
      cable.push_back(cable_in[0]);
      s.push_back(0.0);
      continue;
    }
    const cv::Point2d d = cable_in[i] - cable_in[i - 1];
    const double len = std::hypot(d.x, d.y);
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.0005)));
    for (int k = 1; k <= n; ++k) {
      cable.push_back(cable_in[i - 1] + d * (static_cast<double>(k) / n));
      s.push_back(s.back() + len / n);
    }
  }
  for (const auto& pin : pins) {
    PinContactEstimate c;
    c.pin = pin.id;
    const double rho = pin.radius_m + a, band = rho + tol;
    const std::size_t n = cable.size();
    // Band at point i: + half the width of cable [R, R + 2a] that the top face hides there.
    const cv::Point2d dv = pin.top_offset_m;
    const double R0 = pin.top_radius_table_m;
    auto band_at = [&](const cv::Point2d& p) {
      const cv::Point2d v = p - pin.center_m;
      const double dn = std::hypot(v.x, v.y);
      if (dn <= 0 || R0 <= 0) return band;
      const cv::Point2d u = v * (1.0 / dn);
      const double cr = cross(dv, u), q = R0 * R0 - cr * cr;
      if (q <= 0) return band;
      const double r_top = dv.dot(u) + std::sqrt(q);
      const double hidden = std::clamp(r_top, pin.radius_m, pin.radius_m + 2 * a) - pin.radius_m;
      return band + 0.5 * hidden;
    };
    double min_d = std::numeric_limits<double>::infinity();
    std::size_t best_b = 0, best_e = 0;
    double best_len = -1.0;
    std::size_t i = 0;
    while (i < n) {
      const double di = std::hypot(cable[i].x - pin.center_m.x, cable[i].y - pin.center_m.y);
      min_d = std::min(min_d, di);
      if (di > band_at(cable[i])) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < n &&
             std::hypot(cable[j + 1].x - pin.center_m.x, cable[j + 1].y - pin.center_m.y) <= band_at(cable[j + 1])) {
        ++j;
        min_d = std::min(min_d, std::hypot(cable[j].x - pin.center_m.x, cable[j].y - pin.center_m.y));
      }
      if (s[j] - s[i] > best_len) {
        best_len = s[j] - s[i];
        best_b = i;
        best_e = j;
      }
      i = j + 1;
    }
    c.min_gap = std::isfinite(min_d) ? min_d - rho : std::numeric_limits<double>::infinity();
    if (best_len >= min_length && best_len > 0.0 && best_e > best_b) {
      c.touching = true;
      double swept = 0.0, side_sum = 0.0;
      for (std::size_t k = best_b; k <= best_e; ++k) {
        const cv::Point2d v = cable[k] - pin.center_m;
        if (k < best_e) {
          const cv::Point2d w = cable[k + 1] - pin.center_m;
          swept += std::atan2(cross(v, w), v.dot(w));
        }
        const cv::Point2d t = cable[std::min(k + 1, n - 1)] - cable[k > 0 ? k - 1 : 0];
        const double tn = std::hypot(t.x, t.y);
        if (tn > 0) side_sum += cross(t * (1.0 / tn), -v);
      }
      const double lead = tol > 0 ? std::acos(rho / band) : 0.0;
      c.wrap_angle = std::max(0.0, std::abs(swept) - 2.0 * lead);
      c.side = side_sum > 0 ? 1 : -1;
      c.arc_start = arc_offset + s[best_b] + std::min(rho * std::tan(lead), 0.5 * best_len);
    }
    out.push_back(c);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The localizer.

struct FixtureLocalizer::Impl {
  explicit Impl(const LocalizerOptions& o) : opt(o), extractor(o.contour) {
    dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
    params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    rot.assign(o.markers.size(), -1);
  }

  LocalizerOptions opt;
  ContourExtractor extractor;
  cv::Ptr<cv::aruco::Dictionary> dict;
  cv::Ptr<cv::aruco::DetectorParameters> params;

  // Calibration.
  bool have_h = false;
  cv::Size size;
  cv::Matx33d H0;              // bench (z = 0) -> px
  bool have_pose = false;
  double f = 0.0, cx = 0.0, cy = 0.0;
  cv::Vec3d r1, r2, r3, t;
  double confirmed_t = 0.0;
  int frames_since_search = 0;
  double rms = 0.0;
  std::vector<int> rot;        // per design marker: print rotation, -1 unknown
  std::vector<std::vector<cv::Point2d>> seen_quads;  // this frame's detected markers (px)

  // Pins.
  std::vector<PinEstimate> last_good_pins;  // last frame with all expected pins

  cv::Mat gray, half, band, dist, masked;

  void reset() {
    have_h = have_pose = false;
    frames_since_search = 0;
    seen_quads.clear();
    std::fill(rot.begin(), rot.end(), -1);
    last_good_pins.clear();
    extractor.reset_tracking();
  }

  cv::Matx33d H_at(double h) const {
    if (!have_pose || h == 0.0) return H0;
    const cv::Matx33d K(f, 0, cx, 0, f, cy, 0, 0, 1);
    const cv::Vec3d c3 = t + h * r3;
    const cv::Matx33d M(r1[0], r2[0], c3[0], r1[1], r2[1], c3[1], r1[2], r2[2], c3[2]);
    return K * M;
  }
  cv::Point2d to_bench(const cv::Point2d& px, double h) const { return apply(H_at(h).inv(), px); }
  cv::Point2d to_image(const cv::Point2d& m, double h) const { return apply(H_at(h), m); }
  // px per m of the plane at height h around bench point m.
  double scale_at(const cv::Point2d& m, double h) const {
    const cv::Matx33d H = H_at(h);
    const double e = 0.001;
    const cv::Point2d p0 = apply(H, m), px = apply(H, m + cv::Point2d(e, 0)), py = apply(H, m + cv::Point2d(0, e));
    return std::sqrt(std::abs(cross(px - p0, py - p0))) / e;
  }

  // Focal length and pose from H0 (fixture_localizer.hpp, step 1).
  void estimate_pose() {
    have_pose = false;
    cx = (size.width - 1) * 0.5;
    cy = (size.height - 1) * 0.5;
    cv::Vec3d a, b, c;
    for (int i = 0; i < 2; ++i) {
      a[i] = H0(0, i) - cx * H0(2, i);
      b[i] = H0(1, i) - cy * H0(2, i);
      c[i] = H0(2, i);
    }
    const double A1 = a[0] * a[1] + b[0] * b[1], C1 = c[0] * c[1];
    const double A2 = a[0] * a[0] + b[0] * b[0] - a[1] * a[1] - b[1] * b[1], C2 = c[0] * c[0] - c[1] * c[1];
    const double den = A1 * A1 + A2 * A2;
    if (!(den > 0)) return;
    const double w = -(A1 * C1 + A2 * C2) / den;
    if (!(w > 0)) return;
    const double fe = 1.0 / std::sqrt(w);
    if (!(fe > 0.2 * size.width && fe < 20.0 * size.width)) return;
    f = fe;
    const cv::Matx33d Kinv(1 / f, 0, -cx / f, 0, 1 / f, -cy / f, 0, 0, 1);
    const cv::Matx33d M = Kinv * H0;
    cv::Vec3d m1(M(0, 0), M(1, 0), M(2, 0)), m2(M(0, 1), M(1, 1), M(2, 1)), m3(M(0, 2), M(1, 2), M(2, 2));
    double lambda = 2.0 / (cv::norm(m1) + cv::norm(m2));
    if (m3[2] * lambda < 0) lambda = -lambda;
    r1 = m1 * lambda;
    r2 = m2 * lambda;
    t = m3 * lambda;
    r3 = r1.cross(r2);
    r3 *= 1.0 / cv::norm(r3);
    have_pose = true;
  }

  struct Seen {
    std::size_t design;
    std::vector<cv::Point2d> q;
  };

  std::vector<Seen> detect_markers(const cv::Mat& g) {
    std::vector<Seen> seen;
    auto run = [&](const cv::Rect& r) {
      std::vector<std::vector<cv::Point2f>> corners, rejected;
      std::vector<int> ids;
      cv::aruco::detectMarkers(g(r), dict, corners, ids, params, rejected);
      for (std::size_t i = 0; i < ids.size(); ++i) {
        for (std::size_t d = 0; d < opt.markers.size(); ++d) {
          if (opt.markers[d].id != ids[i]) continue;
          bool dup = false;
          for (const auto& s : seen) dup = dup || s.design == d;
          if (dup) continue;
          Seen s{d, {}};
          for (const auto& p : corners[i]) s.q.emplace_back(p.x + r.x, p.y + r.y);
          seen.push_back(std::move(s));
        }
      }
    };
    const cv::Rect whole(0, 0, g.cols, g.rows);
    if (have_h) {
      for (const auto& m : opt.markers) {
        std::vector<cv::Point2f> q;
        for (int k = 0; k < 4; ++k) {
          const cv::Point2d p = to_image(marker_corner(m, k, 0), 0.0);
          q.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
        }
        cv::Rect r = cv::boundingRect(q);
        const int margin = std::max(24, static_cast<int>(0.35 * std::max(r.width, r.height)));
        r = cv::Rect(r.x - margin, r.y - margin, r.width + 2 * margin, r.height + 2 * margin) & whole;
        if (r.width >= 16 && r.height >= 16) run(r);
      }
    } else {
      run(whole);
    }
    return seen;
  }

  double corner_rms(const cv::Matx33d& H, const std::vector<Seen>& seen) const {
    double ss = 0;
    int n = 0;
    for (const auto& s : seen) {
      double best = std::numeric_limits<double>::infinity();
      for (int r = 0; r < 4; ++r) {
        if (rot[s.design] >= 0 && r != rot[s.design]) continue;  // unknown print rotation: the best one
        double e = 0;
        for (int k = 0; k < 4; ++k) {
          const cv::Point2d d = apply(H, marker_corner(opt.markers[s.design], k, r)) - s.q[k];
          e += d.dot(d);
        }
        best = std::min(best, e);
      }
      ss += best;
      n += 4;
    }
    return n ? std::sqrt(ss / n) : 0.0;
  }

  // Step 1. Returns "" when a homography is usable for this frame, else the reason.
  std::string calibrate(const cv::Mat& g, double t_s, LocalizerView* v) {
    if (have_h && g.size() != size) reset();
    if (have_h && frames_since_search + 1 < opt.marker_period) {
      // Not a marker frame: the kept homography (and the last seen markers' quads for the mask).
      ++frames_since_search;
      const double age = t_s - confirmed_t;
      if (!(age <= opt.calibration_max_age_s)) {
        reset();
        return fmt::format("markers: none confirmed the calibration for {:.2f} s > calibration_max_age {:.2f} s: "
                           "calibration dropped",
                           age, opt.calibration_max_age_s);
      }
      v->markers_searched = false;
      v->calibration_age_s = age;
      v->height_corrected = have_pose;
      return "";
    }
    frames_since_search = 0;
    std::vector<Seen> seen = detect_markers(g);
    if (have_h && seen.size() < opt.markers.size() && seen.size() < 3) {
      // Crops may miss a marker that moved a lot: one full search before judging.
      std::vector<Seen> full;
      const bool keep = have_h;
      have_h = false;
      full = detect_markers(g);
      have_h = keep;
      if (full.size() > seen.size()) seen = std::move(full);
    }
    v->markers_seen = static_cast<int>(seen.size());
    seen_quads.clear();
    for (const auto& s : seen) seen_quads.push_back(s.q);
    if (seen.size() >= 3) {
      // Map of the centres, then each marker's print rotation, then all corners.
      std::vector<cv::Point2f> dc, ic;
      for (const auto& s : seen) {
        const cv::Point2d c = quad_center(s.q);
        dc.emplace_back(static_cast<float>(opt.markers[s.design].center.x), static_cast<float>(opt.markers[s.design].center.y));
        ic.emplace_back(static_cast<float>(c.x), static_cast<float>(c.y));
      }
      cv::Matx33d Hc;
      if (seen.size() == 3) {
        const cv::Mat Am = cv::getAffineTransform(dc.data(), ic.data());
        Hc = cv::Matx33d(Am.at<double>(0, 0), Am.at<double>(0, 1), Am.at<double>(0, 2), Am.at<double>(1, 0),
                         Am.at<double>(1, 1), Am.at<double>(1, 2), 0, 0, 1);
      } else {
        const cv::Mat Hm = cv::findHomography(dc, ic, 0);
        if (Hm.empty()) return "markers: degenerate marker layout (no homography of the centres)";
        Hc = cv::Matx33d(Hm);
      }
      std::vector<cv::Point2d> bench, img;
      for (const auto& s : seen) {
        double best = std::numeric_limits<double>::infinity();
        for (int r = 0; r < 4; ++r) {
          double e = 0;
          for (int k = 0; k < 4; ++k) {
            const cv::Point2d d = apply(Hc, marker_corner(opt.markers[s.design], k, r)) - s.q[k];
            e += d.dot(d);
          }
          if (e < best) {
            best = e;
            rot[s.design] = r;
          }
        }
        for (int k = 0; k < 4; ++k) {
          bench.push_back(marker_corner(opt.markers[s.design], k, rot[s.design]));
          img.push_back(s.q[k]);
        }
      }
      const cv::Mat Hm = cv::findHomography(bench, img, 0);
      if (Hm.empty()) return "markers: no homography from the marker corners";
      const cv::Matx33d H(Hm);
      const double e = corner_rms(H, seen);
      v->marker_rms_px = e;
      if (!(e <= opt.max_marker_rms_px)) {
        have_h = false;
        return fmt::format("markers: {} seen but their corners fit the plate design with RMS {:.2f} px > {:.2f} px "
                           "(wrong `markers` design?)",
                           seen.size(), e, opt.max_marker_rms_px);
      }
      H0 = H;
      have_h = true;
      size = g.size();
      rms = e;
      confirmed_t = t_s;
      estimate_pose();
    } else if (!seen.empty()) {
      if (!have_h)
        return fmt::format("markers: only {} of {} seen, need 3 for a first calibration", seen.size(), opt.markers.size());
      const double e = corner_rms(H0, seen);
      v->marker_rms_px = e;
      if (!(e <= opt.max_marker_rms_px)) {
        reset();
        return fmt::format("markers: the {} seen lie {:.1f} px (RMS) off the kept calibration: camera moved? "
                           "calibration dropped",
                           seen.size(), e);
      }
      confirmed_t = t_s;
    } else {
      if (!have_h) return fmt::format("markers: none of the {} plate markers found", opt.markers.size());
      const double age = t_s - confirmed_t;
      if (!(age <= opt.calibration_max_age_s)) {
        reset();
        return fmt::format("markers: none seen for {:.2f} s > calibration_max_age {:.2f} s: calibration dropped", age,
                           opt.calibration_max_age_s);
      }
    }
    v->calibration_age_s = t_s - confirmed_t;
    v->height_corrected = have_pose;
    return "";
  }

  // Step 2: one pin refined at full resolution around (c0, r0) with a search half-window w.
  struct Refined {
    bool ok = false;
    std::string why;
    CircleFit fit;                // the disc's innermost edge (inside a rim ring)
    double rim_px = 0.0;          // rim ring width where its outer edge is seen (0: none)
    double edge_fraction = 0.0;
  };
  Refined refine(const cv::Mat& g, cv::Point2d c0, double r0, double w, double rmin_px, double rmax_px) const {
    Refined out;
    constexpr int kRays = 72;
    constexpr double kMinGrad = 8.0;  // DN per px: an edge of >= ~20 DN after the optics' blur
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<cv::Point2d> pts;
      std::vector<double> rim;
      int rays_ok = 0;
      // Pass 0 walks out from well inside the disc; pass 1 stays within w of the first circle.
      const double s0 = pass == 0 ? std::max(1.0, 0.3 * r0) : std::max(1.0, r0 - w);
      const double s1 = r0 + w + 10.0, step = 0.5;
      const double band0 = pass == 0 ? s0 : r0 - w;
      const int n = static_cast<int>((s1 - s0) / step) + 1;
      std::vector<double> p(n), q(n), d(n);
      for (int k = 0; k < kRays; ++k) {
        const double th = 2 * kPi * k / kRays;
        const cv::Point2d dir(std::cos(th), std::sin(th));
        bool inside = true;
        for (int j = 0; j < n && inside; ++j) {
          const cv::Point2d x = c0 + dir * (s0 + j * step);
          inside = sample(g, x.x, x.y, &p[j]);
        }
        if (!inside || n < 8) continue;
        q[0] = p[0];
        q[n - 1] = p[n - 1];
        for (int j = 1; j + 1 < n; ++j) q[j] = 0.25 * (p[j - 1] + 2 * p[j] + p[j + 1]);
        std::fill(d.begin(), d.end(), 0.0);
        for (int j = 2; j + 2 < n; ++j) d[j] = std::abs(q[j + 1] - q[j - 1]);  // DN per px
        // The innermost edge of the disc (a darker rim ring, when there is one, gives its inner
        // edge: visible all round, unlike the outer one, which merges with the pin's wall).
        int jb = -1;
        for (int j = 3; j + 3 < n; ++j) {
          const double s = s0 + j * step;
          if (s < band0 || s > r0 + w) continue;
          if (d[j] >= kMinGrad && d[j] >= d[j - 1] && d[j] > d[j + 1]) {
            jb = j;
            break;
          }
        }
        if (jb < 0) continue;
        const double den = d[jb - 1] - 2 * d[jb] + d[jb + 1];
        const double off = den < 0 ? std::clamp(0.5 * (d[jb - 1] - d[jb + 1]) / den, -0.5, 0.5) : 0.0;
        const double e1 = s0 + (jb + off) * step;
        pts.push_back(c0 + dir * e1);
        ++rays_ok;
        // The rim's outer edge, 1.5..8 px further out, where it is visible.
        for (int j = jb + 3; j + 1 < n && s0 + j * step <= e1 + 8.0; ++j) {
          if (d[j] >= kMinGrad && d[j] >= d[j - 1] && d[j] > d[j + 1] && s0 + j * step >= e1 + 1.5) {
            const double dn = d[j - 1] - 2 * d[j] + d[j + 1];
            const double o = dn < 0 ? std::clamp(0.5 * (d[j - 1] - d[j + 1]) / dn, -0.5, 0.5) : 0.0;
            rim.push_back(s0 + (j + o) * step - e1);
            break;
          }
        }
      }
      CircleFit fit = fit_circle(pts);
      if (!fit.ok) {
        out.why = fmt::format("no circle through the edge points ({} of {} rays)", rays_ok, kRays);
        return out;
      }
      // Trim outliers, refit.
      std::vector<double> res;
      for (const auto& pt : pts) res.push_back(std::abs(std::hypot(pt.x - fit.center.x, pt.y - fit.center.y) - fit.radius));
      const double lim = std::max(3.0 * 1.4826 * median(res), 0.7);
      std::vector<cv::Point2d> kept;
      for (std::size_t i = 0; i < pts.size(); ++i)
        if (res[i] <= lim) kept.push_back(pts[i]);
      out.edge_fraction = static_cast<double>(kept.size()) / kRays;
      fit = fit_circle(kept);
      if (!fit.ok) {
        out.why = "circle fit failed after trimming";
        return out;
      }
      out.fit = fit;
      out.rim_px = rim.size() >= kRays / 6 ? median(rim) : 0.0;
      c0 = fit.center;
      r0 = fit.radius;
      w = 3.0;
    }
    if (out.edge_fraction < 0.6) {
      out.why = fmt::format("edges on {:.0f} % of the rays (< 60 %)", 100 * out.edge_fraction);
      return out;
    }
    if (!(out.fit.rms <= opt.max_pin_residual_px)) {
      out.why = fmt::format("circle residual {:.2f} px > {:.2f} px", out.fit.rms, opt.max_pin_residual_px);
      return out;
    }
    if (out.fit.radius + out.rim_px < rmin_px || out.fit.radius + out.rim_px > rmax_px) {
      out.why = fmt::format("radius {:.1f} px outside {:.1f}..{:.1f} px", out.fit.radius + out.rim_px, rmin_px, rmax_px);
      return out;
    }
    // Flat interior brighter than the cable.
    double sum = 0, sum2 = 0;
    int n = 0;
    const double ri = 0.6 * out.fit.radius;
    for (double dy = -ri; dy <= ri; dy += 2.0)
      for (double dx = -ri; dx <= ri; dx += 2.0) {
        if (dx * dx + dy * dy > ri * ri) continue;
        double val;
        if (!sample(g, out.fit.center.x + dx, out.fit.center.y + dy, &val)) continue;
        sum += val;
        sum2 += val * val;
        ++n;
      }
    const double mean = n ? sum / n : 0, sd = n ? std::sqrt(std::max(0.0, sum2 / n - mean * mean)) : 0;
    if (n < 4 || sd > 12.0 || mean < opt.contour.gray_threshold) {
      out.why = fmt::format("interior not a flat pin top (mean {:.0f} DN, SD {:.1f} DN)", mean, sd);
      return out;
    }
    out.ok = true;
    return out;
  }

  PinEstimate to_pin(const Refined& r) const {
    PinEstimate p;
    p.center_px = r.fit.center;
    p.edge_radius_px = r.fit.radius;
    p.radius_px = r.fit.radius + r.rim_px;
    p.rms_px = r.fit.rms;
    p.edge_fraction = r.edge_fraction;
    p.center_m = to_bench(r.fit.center, opt.pin_height);
    p.radius_m = p.radius_px / scale_at(p.center_m, opt.pin_height);
    if (have_pose && opt.pin_height > 0) {
      const cv::Point2d on_table = to_bench(r.fit.center, 0.0);
      p.top_offset_m = on_table - p.center_m;
      p.top_radius_table_m = p.radius_px / scale_at(on_table, 0.0);
    }
    return p;
  }

  static void number(std::vector<PinEstimate>* pins) {
    std::sort(pins->begin(), pins->end(), [](const PinEstimate& a, const PinEstimate& b) {
      if (std::abs(a.center_m.x - b.center_m.x) > 0.002) return a.center_m.x < b.center_m.x;
      return a.center_m.y < b.center_m.y;
    });
    for (std::size_t i = 0; i < pins->size(); ++i) (*pins)[i].id = static_cast<int>(i);
  }

  bool inside_marker(const cv::Point2d& p) const {
    for (const auto& m : opt.markers) {
      std::vector<cv::Point2f> q;
      for (int k = 0; k < 4; ++k) {
        // The quad grown by 50 % (the print's white margin).
        const cv::Point2d c = m.center + (marker_corner(m, k, 0) - m.center) * 1.5;
        const cv::Point2d x = to_image(c, 0.0);
        q.emplace_back(static_cast<float>(x.x), static_cast<float>(x.y));
      }
      if (cv::pointPolygonTest(q, cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)), false) >= 0)
        return true;
    }
    return false;
  }

  // Step 2. Returns the failure (empty: every expected pin found) and sets v->pins.
  std::pair<ViewQuality, std::string> find_pins(const cv::Mat& g, LocalizerView* v) {
    // expected_pins -1: any number >= 1; the count of the first good search is kept (tracking,
    // naming a pin that goes missing) until reset(). 0: no pin on the table (no search).
    if (opt.expected_pins == 0) return {ViewQuality::kOk, ""};
    const bool any = opt.expected_pins < 0;
    const int expected = any ? static_cast<int>(last_good_pins.size()) : opt.expected_pins;
    const cv::Point2d mid = to_bench(cv::Point2d(g.cols * 0.5, g.rows * 0.5), opt.pin_height);
    const double sc = scale_at(mid, opt.pin_height);
    const double rmin_px = opt.pin_radius_min * sc * 0.8, rmax_px = opt.pin_radius_max * sc * 1.25;
    std::vector<std::string> failures;
    // Tracking: refine the last good pins in place.
    if (expected > 0 && static_cast<int>(last_good_pins.size()) == expected) {
      std::vector<PinEstimate> pins;
      for (const auto& lp : last_good_pins) {
        const Refined r = refine(g, lp.center_px, lp.edge_radius_px, std::max(3.0, 0.15 * lp.radius_px), rmin_px, rmax_px);
        if (r.ok) {
          PinEstimate p = to_pin(r);
          p.id = lp.id;
          pins.push_back(p);
        } else {
          failures.push_back(fmt::format("pin {} at ({:.3f}, {:.3f}) m: {}", lp.id + 1, lp.center_m.x, lp.center_m.y, r.why));
        }
      }
      if (failures.empty()) {
        v->pins = pins;
        v->pins_tracked = true;
        last_good_pins = pins;
        return {ViewQuality::kOk, ""};
      }
    }
    // Search: discs of pin-top grey (between the cable's threshold + 10 DN and the table's
    // median - 15 DN; the darker rim ring separates a top face from the table) opened by 5 px,
    // each candidate refined.
    double table = 0.0;
    {
      cv::Mat sub;
      cv::resize(g, sub, cv::Size(std::max(1, g.cols / 16), std::max(1, g.rows / 16)), 0, 0, cv::INTER_NEAREST);
      std::vector<double> vals(sub.begin<std::uint8_t>(), sub.end<std::uint8_t>());
      table = median(vals);
    }
    const double lo = opt.contour.gray_threshold + 10.0, hi = table - 15.0;
    std::vector<cv::Vec3f> circles;
    if (hi > lo) {
      cv::inRange(g, cv::Scalar(lo), cv::Scalar(hi), band);
      cv::morphologyEx(band, band, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
      // Each region's deepest point (distance transform) is a candidate centre, its depth the
      // radius: a top face stays a disc even where a table blotch or the wall's blur touches it.
      cv::distanceTransform(band, dist, cv::DIST_L2, 3);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(band, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      const double rmin_c = 0.6 * rmin_px, rmax_c = rmax_px;
      for (const auto& c : contours) {
        const double area = cv::contourArea(c);
        if (area < kPi * rmin_c * rmin_c) continue;
        const cv::Rect box = cv::boundingRect(c);
        double depth = 0;
        cv::Point at;
        cv::minMaxLoc(dist(box), nullptr, &depth, nullptr, &at);
        if (depth < rmin_c || depth > rmax_c) continue;
        circles.emplace_back(static_cast<float>(at.x + box.x), static_cast<float>(at.y + box.y), static_cast<float>(depth));
      }
    }
    std::vector<PinEstimate> found;
    for (const auto& c : circles) {
      const cv::Point2d c0(c[0], c[1]);
      const double r0 = c[2];
      if (inside_marker(c0)) continue;
      const Refined r = refine(g, c0, r0, std::max(4.0, 0.3 * r0), rmin_px, rmax_px);
      if (!r.ok) continue;
      bool dup = false;
      for (const auto& p : found)
        dup = dup || std::hypot(p.center_px.x - r.fit.center.x, p.center_px.y - r.fit.center.y) < 0.5 * p.radius_px;
      if (!dup) found.push_back(to_pin(r));
    }
    number(&found);
    if (any && expected == 0) {
      v->pins = found;
      if (found.empty())
        return {ViewQuality::kPinOccluded, "pins: none found (expected_pins -1: any number, at least 1)"};
      last_good_pins = found;
      return {ViewQuality::kOk, ""};
    }
    if (static_cast<int>(found.size()) == expected) {
      v->pins = found;
      last_good_pins = found;
      return {ViewQuality::kOk, ""};
    }
    if (static_cast<int>(found.size()) > expected) {
      v->pins = found;
      std::string list;
      for (const auto& p : found) list += fmt::format(" ({:.3f}, {:.3f})", p.center_m.x, p.center_m.y);
      return {ViewQuality::kRejected,
              fmt::format("pins: {} circles pass the pin checks, expected_pins is {}: at{} m", found.size(), expected, list)};
    }
    // Fewer: name the missing ones by their number in the last good view.
    if (static_cast<int>(last_good_pins.size()) == expected) {
      for (auto& p : found) {
        double best = 1e9;
        for (const auto& lp : last_good_pins) {
          const double d = std::hypot(lp.center_px.x - p.center_px.x, lp.center_px.y - p.center_px.y);
          if (d < best) {
            best = d;
            p.id = lp.id;
          }
        }
      }
      if (failures.empty())
        for (const auto& lp : last_good_pins) {
          bool hit = false;
          for (const auto& p : found) hit = hit || p.id == lp.id;
          if (!hit) failures.push_back(fmt::format("pin {} at ({:.3f}, {:.3f}) m not found", lp.id + 1, lp.center_m.x, lp.center_m.y));
        }
    }
    v->pins = found;
    std::string why = fmt::format("pins: {} of {} found", found.size(), expected);
    for (const auto& f : failures) why += "; " + f;
    return {ViewQuality::kPinOccluded, why};
  }

  // Table level around a region: median of the samples on a closed curve that are not cable-dark.
  double table_level(const cv::Mat& g, const std::vector<cv::Point2d>& ring) const {
    std::vector<double> vals;
    for (const auto& p : ring) {
      double v;
      if (sample(g, p.x, p.y, &v) && v >= opt.contour.gray_threshold) vals.push_back(v);
    }
    return vals.empty() ? 255.0 : median(vals);
  }

  void mask(const cv::Mat& image, const cv::Mat& g, const std::vector<PinEstimate>& pins) {
    image.copyTo(masked);
    for (const auto& q : seen_quads) {
      const cv::Point2d c = quad_center(q);
      std::vector<cv::Point2d> ring;
      std::vector<cv::Point> poly;
      for (int k = 0; k < 4; ++k) {
        const cv::Point2d e = q[k] - c;
        const double n = std::hypot(e.x, e.y);
        const cv::Point2d grown = c + e * ((n + 4.0) / std::max(n, 1.0));
        poly.emplace_back(static_cast<int>(std::lround(grown.x)), static_cast<int>(std::lround(grown.y)));
        for (int j = 0; j < 8; ++j) {
          const cv::Point2d a = c + e * 1.4, b = c + (q[(k + 1) % 4] - c) * 1.4;
          ring.push_back(a + (b - a) * (j / 8.0));
        }
      }
      const double level = table_level(g, ring);
      cv::fillConvexPoly(masked, poly, cv::Scalar::all(level));
    }
    for (const auto& p : pins) {
      std::vector<cv::Point2d> ring;
      for (int k = 0; k < 64; ++k) {
        const double th = 2 * kPi * k / 64;
        ring.push_back(p.center_px + cv::Point2d(std::cos(th), std::sin(th)) * (p.radius_px + 6.0));
      }
      const double level = table_level(g, ring);
      const cv::Scalar fill = cv::Scalar::all(level);
      // The pin's side wall: the hull of the top face and the base circle (known once the camera
      // pose is); its pixels brighter than (wall level - 25 DN) become table, the cable drawn
      // over it stays.
      if (have_pose && opt.pin_height > 0) {
        const std::vector<cv::Point2f> hull = pin_silhouette(p, 2.0);
        const cv::Rect box = cv::boundingRect(hull) & cv::Rect(0, 0, g.cols, g.rows);
        if (box.area() > 0) {
          cv::Mat region(box.size(), CV_8UC1, cv::Scalar(0));
          std::vector<cv::Point> poly;
          for (const auto& h : hull)
            poly.emplace_back(static_cast<int>(std::lround(h.x - box.x)), static_cast<int>(std::lround(h.y - box.y)));
          cv::fillConvexPoly(region, poly, cv::Scalar(255));
          cv::circle(region, cv::Point(static_cast<int>(std::lround(p.center_px.x - box.x)),
                                       static_cast<int>(std::lround(p.center_px.y - box.y))),
                     static_cast<int>(std::ceil(p.radius_px + 2.0)), cv::Scalar(0), cv::FILLED);
          std::vector<double> wall;
          for (int y = 0; y < box.height; ++y)
            for (int x = 0; x < box.width; ++x)
              if (region.at<std::uint8_t>(y, x)) wall.push_back(g.at<std::uint8_t>(y + box.y, x + box.x));
          if (!wall.empty()) {
            const double T = median(wall) - 25.0;
            for (int y = 0; y < box.height; ++y)
              for (int x = 0; x < box.width; ++x)
                if (region.at<std::uint8_t>(y, x) && g.at<std::uint8_t>(y + box.y, x + box.x) >= T) {
                  if (masked.channels() == 1)
                    masked.at<std::uint8_t>(y + box.y, x + box.x) = cv::saturate_cast<std::uint8_t>(level);
                  else
                    masked.at<cv::Vec3b>(y + box.y, x + box.x) = cv::Vec3b::all(cv::saturate_cast<std::uint8_t>(level));
                }
          }
        }
      }
      cv::circle(masked, cv::Point(static_cast<int>(std::lround(p.center_px.x)), static_cast<int>(std::lround(p.center_px.y))),
                 static_cast<int>(std::ceil(p.radius_px + 2.0)), fill, cv::FILLED);
      if (have_pose && opt.pin_height > 0) clear_residue(g, p, level);
    }
  }

  /// The pin's outline in the image: the convex hull of its top face and its base circle (the
  /// side wall between them), each grown by `grow_px`. Needs the camera pose.
  std::vector<cv::Point2f> pin_silhouette(const PinEstimate& p, double grow_px) const {
    const cv::Point2d base = to_image(p.center_m, 0.0);
    const double rb = p.radius_m * scale_at(p.center_m, 0.0);
    std::vector<cv::Point2f> pts;
    for (int k = 0; k < 48; ++k) {
      const double th = 2 * kPi * k / 48;
      const cv::Point2d u(std::cos(th), std::sin(th));
      const cv::Point2d a = p.center_px + u * (p.radius_px + grow_px), b = base + u * (rb + grow_px);
      pts.emplace_back(static_cast<float>(a.x), static_cast<float>(a.y));
      pts.emplace_back(static_cast<float>(b.x), static_cast<float>(b.y));
    }
    std::vector<cv::Point2f> hull;
    cv::convexHull(pts, hull);
    return hull;
  }

  // What the wall fill leaves of a pin: the dark outline of its base and wall (a thin arc a few
  // px wide just inside or outside the hull, darker than the wall level) that is cable-coloured
  // but not the cable. Every cable-dark piece that lies wholly within the pin's outline grown by
  // kResidueGrow px becomes table; a piece that reaches beyond it (the cable passing or lying on
  // the pin: it is long and runs on across the table) stays. Without this the camera_contours
  // tracker saw ~300 px of it outside its tracked ROI and searched the whole frame every frame
  // (the localizer then cost 3x the pipeline alone).
  void clear_residue(const cv::Mat& g, const PinEstimate& p, double level) {
    constexpr double kResidueGrow = 8.0;  // px beyond the top face and the base circle
    const std::vector<cv::Point2f> hull = pin_silhouette(p, kResidueGrow);
    const cv::Rect box = (cv::boundingRect(hull) + cv::Size(4, 4) - cv::Point(2, 2)) & cv::Rect(0, 0, g.cols, g.rows);
    if (box.area() <= 0) return;
    cv::Mat region(box.size(), CV_8UC1, cv::Scalar(0));
    std::vector<cv::Point> poly;
    for (const auto& h : hull) poly.emplace_back(static_cast<int>(std::lround(h.x - box.x)), static_cast<int>(std::lround(h.y - box.y)));
    cv::fillConvexPoly(region, poly, cv::Scalar(255));
    const int thr = opt.contour.gray_threshold > 0 ? opt.contour.gray_threshold : 100;
    cv::Mat mg;
    if (masked.channels() == 1)
      mg = masked(box);
    else
      cv::cvtColor(masked(box), mg, cv::COLOR_BGR2GRAY);
    cv::Mat dark = mg < thr;
    cv::Mat labels;
    const int n = cv::connectedComponents(dark, labels, 8, CV_32S);
    if (n <= 1) return;
    std::vector<char> reaches_out(static_cast<std::size_t>(n), 0);
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x) {
        const int l = labels.at<int>(y, x);
        if (l > 0 && !region.at<std::uint8_t>(y, x)) reaches_out[static_cast<std::size_t>(l)] = 1;
      }
    const auto lv = cv::saturate_cast<std::uint8_t>(level);
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x) {
        const int l = labels.at<int>(y, x);
        if (l <= 0 || reaches_out[static_cast<std::size_t>(l)]) continue;
        if (masked.channels() == 1)
          masked.at<std::uint8_t>(y + box.y, x + box.x) = lv;
        else
          masked.at<cv::Vec3b>(y + box.y, x + box.x) = cv::Vec3b::all(lv);
      }
  }

  LocalizerView process(const cv::Mat& image, double t_s, const std::optional<GripperPoses>& grippers) {
    LocalizerView v;
    if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
      v.quality = ViewQuality::kRejected;
      v.reason = image.empty() ? "frame: empty image"
                               : fmt::format("frame: unsupported pixel type {} (mono8 or bgr8)", image.type());
      return v;
    }
    if (image.channels() == 3)
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    else
      gray = image;
    {
      cv::Mat sub;
      cv::resize(gray, sub, cv::Size(std::max(1, gray.cols / 8), std::max(1, gray.rows / 8)), 0, 0, cv::INTER_NEAREST);
      cv::Scalar mean, sd;
      cv::meanStdDev(sub, mean, sd);
      if (sd[0] < 3.0) {
        v.quality = ViewQuality::kRejected;
        v.reason = fmt::format("frame: uniform (mean {:.0f} DN, SD {:.1f} DN): lens cap, blank or saturated frame",
                               mean[0], sd[0]);
        return v;
      }
    }
    using clk = std::chrono::steady_clock;
    auto ms_since = [](clk::time_point a) { return std::chrono::duration<double, std::milli>(clk::now() - a).count(); };
    auto t0 = clk::now();
    const std::string calib = calibrate(gray, t_s, &v);
    v.ms_calibration = ms_since(t0);
    if (!calib.empty()) {
      v.quality = ViewQuality::kNoCalibration;
      v.reason = calib;
      return v;
    }
    std::vector<std::pair<ViewQuality, std::string>> problems;
    t0 = clk::now();
    const auto pin_result = find_pins(gray, &v);
    v.ms_pins = ms_since(t0);
    t0 = clk::now();
    if (pin_result.first != ViewQuality::kOk) problems.push_back(pin_result);
    // Cable.
    mask(image, gray, v.pins);
    v.contour = extractor.extract(masked);
    if (!v.contour.ok()) {
      problems.push_back({ViewQuality::kCableNotFound, fmt::format("cable: {} ({})", to_string(v.contour.status),
                                                                   v.contour.reason)});
    } else {
      const cv::Point2d midpx = v.contour.points[v.contour.points.size() / 2];
      const double diameter = v.contour.width_px / scale_at(to_bench(midpx, 0.0), 0.0);
      v.cable_diameter_m = diameter;
      const double a = 0.5 * diameter;
      v.cable_px = v.contour.points;
      for (const auto& p : v.cable_px) v.cable_m.push_back(to_bench(p, a));
      double arc_offset = 0.0;
      if (!grippers) {
        problems.push_back({ViewQuality::kCableNotFound,
                            "cable: no gripper readback yet (dlo/gripper_state): which end is F is unknown"});
      } else {
        auto dist = [](const cv::Point2d& p, const cv::Point2d& q) { return std::hypot(p.x - q.x, p.y - q.y); };
        const cv::Point2d first = v.cable_m.front(), last = v.cable_m.back();
        const double keep = dist(first, grippers->f) + dist(last, grippers->m);
        const double swap = dist(first, grippers->m) + dist(last, grippers->f);
        if (std::abs(keep - swap) < 0.01) {
          problems.push_back({ViewQuality::kCableNotFound,
                              fmt::format("cable: ends ambiguous (end-to-gripper sums {:.3f} / {:.3f} m)", keep, swap)});
        } else {
          if (swap < keep) {
            std::reverse(v.cable_m.begin(), v.cable_m.end());
            std::reverse(v.cable_px.begin(), v.cable_px.end());
          }
          const double df = dist(v.cable_m.front(), grippers->f), dm = dist(v.cable_m.back(), grippers->m);
          arc_offset = df;
          if (df > opt.max_end_distance || dm > opt.max_end_distance)
            problems.push_back({ViewQuality::kRejected,
                                fmt::format("cable: ends {:.3f} m from F and {:.3f} m from M (> max_end_distance "
                                            "{:.3f} m): not the held cable?",
                                            df, dm, opt.max_end_distance)});
        }
      }
      if (!v.pins.empty())
        v.contacts = contacts_along(v.cable_m, v.pins, a, opt.contact_tolerance, opt.min_contact_length, arc_offset);
    }
    v.ms_cable = ms_since(t0);
    if (problems.empty()) {
      v.quality = ViewQuality::kOk;
      return v;
    }
    auto rank = [](ViewQuality q) {
      switch (q) {
        case ViewQuality::kNoCalibration: return 0;
        case ViewQuality::kPinOccluded: return 1;
        case ViewQuality::kCableNotFound: return 2;
        default: return 3;
      }
    };
    v.quality = problems.front().first;
    for (const auto& p : problems) {
      if (rank(p.first) < rank(v.quality)) v.quality = p.first;
      v.reason += (v.reason.empty() ? "" : "; ") + p.second;
    }
    return v;
  }
};

FixtureLocalizer::FixtureLocalizer(const LocalizerOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  impl_ = std::make_unique<Impl>(options_);
}
FixtureLocalizer::~FixtureLocalizer() = default;

LocalizerView FixtureLocalizer::process(const cv::Mat& image, double t_s, const std::optional<GripperPoses>& grippers) {
  try {
    return impl_->process(image, t_s, grippers);
  } catch (const std::exception& e) {
    LocalizerView v;
    v.quality = ViewQuality::kRejected;
    v.reason = fmt::format("frame: internal error: {}", e.what());
    return v;
  }
}
bool FixtureLocalizer::calibrated() const { return impl_->have_h; }
cv::Point2d FixtureLocalizer::image_to_bench(const cv::Point2d& px, double h) const {
  if (!impl_->have_h) throw std::logic_error("FixtureLocalizer::image_to_bench: not calibrated");
  return impl_->to_bench(px, h);
}
cv::Point2d FixtureLocalizer::bench_to_image(const cv::Point2d& m, double h) const {
  if (!impl_->have_h) throw std::logic_error("FixtureLocalizer::bench_to_image: not calibrated");
  return impl_->to_image(m, h);
}
double FixtureLocalizer::focal_px() const { return impl_->have_h && impl_->have_pose ? impl_->f : 0.0; }
void FixtureLocalizer::reset() { impl_->reset(); }

}  // namespace pliant::sensing
