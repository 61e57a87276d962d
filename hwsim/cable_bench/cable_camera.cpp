#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/edge_band_distance.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define PLIANT_CABLE_CAMERA_AVX2 1
#endif

namespace pliant::hwsim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The sensor pass over one row of `row_len` samples: lighting (per-sample gain, null: none),
// read + shot noise (sd_lut by signal level, a standard normal draw from `table` per sample,
// 16 bits of a splitmix64 draw each: one draw per 4 samples, a row starting a fresh draw),
// rounding and 8-bit saturation. From sample x on (x a multiple of 4).
inline void noise_row_scalar(const float* s, const float* gain, std::uint8_t* o, int x, int row_len,
                             std::uint64_t& rng, const float* sd_lut, const float* table) {
  while (x < row_len) {
    std::uint64_t r = splitmix64(rng);
    for (int k = 0; k < 4 && x < row_len; ++k, ++x) {
      const float v = gain ? s[x] * gain[x] : s[x];
      const int lvl = std::clamp(static_cast<int>(v), 0, 255);
      const float nv = v + sd_lut[lvl] * table[r & 0xFFFF] + 0.5f;
      r >>= 16;
      o[x] = static_cast<std::uint8_t>(std::clamp(nv, 0.0f, 255.0f));
    }
  }
}

#ifdef PLIANT_CABLE_CAMERA_AVX2
// The same, 8 samples at a time: the same draws in the same order, the same float operations
// (multiply, then add, add: no fused multiply-add), truncation and saturation as the scalar
// pass, hence the same bytes (test_cable_camera_frames.cpp).
__attribute__((target("avx2"))) void noise_row_avx2(const float* s, const float* gain, std::uint8_t* o, int row_len,
                                                    std::uint64_t& rng, const float* sd_lut, const float* table) {
  const __m256 zero = _mm256_setzero_ps(), top = _mm256_set1_ps(255.0f), half = _mm256_set1_ps(0.5f);
  const __m256i izero = _mm256_setzero_si256(), i255 = _mm256_set1_epi32(255);
  std::uint64_t state = rng;  // a local: the stores below may alias anything
  int x = 0;
  for (; x + 8 <= row_len; x += 8) {
    const std::uint64_t r0 = splitmix64(state);
    const std::uint64_t r1 = splitmix64(state);
    // The draws by plain loads put together in registers: a vector gather from the 256 KiB
    // table is slower, and so were the loads through a stack array (8 stores read back by
    // one vector load: a store-forwarding stall, 2.2x the pass's time on this machine).
    const __m256 g = _mm256_setr_ps(table[r0 & 0xFFFF], table[(r0 >> 16) & 0xFFFF], table[(r0 >> 32) & 0xFFFF],
                                    table[r0 >> 48], table[r1 & 0xFFFF], table[(r1 >> 16) & 0xFFFF],
                                    table[(r1 >> 32) & 0xFFFF], table[r1 >> 48]);
    __m256 v = _mm256_loadu_ps(s + x);
    if (gain) v = _mm256_mul_ps(v, _mm256_loadu_ps(gain + x));
    const __m256i lvl = _mm256_min_epi32(_mm256_max_epi32(_mm256_cvttps_epi32(v), izero), i255);
    const __m256 sd = _mm256_i32gather_ps(sd_lut, lvl, 4);
    __m256 nv = _mm256_add_ps(_mm256_add_ps(v, _mm256_mul_ps(sd, g)), half);
    nv = _mm256_max_ps(_mm256_min_ps(nv, top), zero);
    const __m256i q = _mm256_cvttps_epi32(nv);
    const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(o + x), _mm_packus_epi16(w, w));
  }
  rng = state;
  noise_row_scalar(s, gain, o, x, row_len, rng, sd_lut, table);
}

bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

// Smooth zero-mean unit-SD noise field at `cell` px correlation length.
cv::Mat smooth_noise(cv::RNG& rng, int w, int h, int cell) {
  cv::Mat small(h / cell + 3, w / cell + 3, CV_32F);
  rng.fill(small, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat big;
  cv::resize(small, big, cv::Size((small.cols - 1) * cell, (small.rows - 1) * cell), 0, 0, cv::INTER_CUBIC);
  cv::Mat out = big(cv::Rect(cell, cell, w, h)).clone();
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  out = (out - mean[0]) / std::max(sd[0], 1e-9);
  return out;
}

// The part of a frame a renderer redraws: `inner`, the drawn box (x0..x1, y0..y1 px) grown by
// `pad` px, and `outer`, that grown by the blur's reach, both clipped to the image; inner is
// empty when nothing is drawn.
struct DirtyPatch {
  cv::Rect inner, outer;
};
DirtyPatch dirty_patch(bool any, double x0, double y0, double x1, double y1, int pad, double blur_sigma_px,
                       const cv::Rect& image) {
  DirtyPatch d;
  if (!any) return d;
  d.inner = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - pad, static_cast<int>(std::floor(y0)) - pad),
                     cv::Point(static_cast<int>(std::ceil(x1)) + pad + 1, static_cast<int>(std::ceil(y1)) + pad + 1)) &
            image;
  const int blur_margin = static_cast<int>(std::ceil(4.0 * blur_sigma_px)) + 2;
  d.outer = cv::Rect(d.inner.x - blur_margin, d.inner.y - blur_margin, d.inner.width + 2 * blur_margin,
                     d.inner.height + 2 * blur_margin) &
            image;
  return d;
}
}  // namespace

bool CameraOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (width < 16 || height < 16 || width > 16384 || height > 16384)
    return fail(fmt::format("camera resolution {}x{} must be within 16..16384 px", width, height));
  if (!(focal_px > 1.0) || !std::isfinite(focal_px)) return fail(fmt::format("focal_px {} must be > 1", focal_px));
  if (!(position[2] > 0.0)) return fail(fmt::format("camera height {} m must be > 0 (above the bench plane)", position[2]));
  for (double a : rpy_deg)
    if (!(std::abs(a) <= 45.0)) return fail(fmt::format("camera tilt angle {} deg must be within +-45 deg", a));
  return true;
}

bool RenderOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(cable_diameter > 0.0 && cable_diameter < 0.1))
    return fail(fmt::format("cable_diameter {} m must be in (0, 0.1)", cable_diameter));
  for (double c : cable_bgr)
    if (!(c >= 0.0 && c <= 255.0)) return fail(fmt::format("cable colour component {} must be in [0, 255]", c));
  if (!(background_level >= 0.0 && background_level <= 255.0))
    return fail(fmt::format("background_level {} must be in [0, 255]", background_level));
  if (!(background_contrast >= 0.0 && background_contrast <= 100.0))
    return fail(fmt::format("background_contrast {} must be in [0, 100]", background_contrast));
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 20.0))
    return fail(fmt::format("blur_sigma_px {} must be in [0, 20]", blur_sigma_px));
  if (!(noise_sd >= 0.0 && noise_sd <= 100.0)) return fail(fmt::format("noise_sd {} must be in [0, 100]", noise_sd));
  if (!(shot_noise_gain >= 0.0 && shot_noise_gain <= 10.0))
    return fail(fmt::format("shot_noise_gain {} must be in [0, 10]", shot_noise_gain));
  if (draw_grippers) {
    if (!(gripper_length > 0.0 && gripper_length < 1.0) || !(gripper_width > 0.0 && gripper_width < 1.0) ||
        !(gripper_height >= 0.0 && gripper_height < 0.5))
      return fail(fmt::format("gripper box {} x {} x {} m must be within (0, 1) x (0, 1) x [0, 0.5)", gripper_length,
                              gripper_width, gripper_height));
    if (!(gripper_overlap >= 0.0 && gripper_overlap < gripper_length))
      return fail(fmt::format("gripper_overlap {} m must be in [0, gripper_length {})", gripper_overlap, gripper_length));
    if (!(gripper_level >= 0.0 && gripper_level <= 255.0))
      return fail(fmt::format("gripper_level {} must be in [0, 255]", gripper_level));
  }
  return true;
}

CameraOptions routing_camera_options() {
  CameraOptions c;
  c.position = {-0.10, -0.06, 0.95};
  return c;
}

std::vector<CalibrationMarker> default_calibration_markers() {
  return {{0, -0.30, -0.21, 0.04}, {1, 0.30, -0.21, 0.04}, {2, 0.30, 0.21, 0.04}, {3, -0.30, 0.21, 0.04}};
}

bool TableFixtures::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(pin_height > 0.0 && pin_height < 0.3)) return fail(fmt::format("pin_height {} m must be in (0, 0.3)", pin_height));
  for (double l : {pin_level, pin_rim_level, marker_ink, marker_paper})
    if (!(l >= 0.0 && l <= 255.0)) return fail(fmt::format("fixture grey level {} must be in [0, 255]", l));
  for (std::size_t i = 0; i < pins.size(); ++i) {
    const Pin& p = pins[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !(p.radius > 0.0 && p.radius < 0.2))
      return fail(fmt::format("pin {} ({}, {}, r {}) m: non-finite or radius not in (0, 0.2)", i, p.x, p.y, p.radius));
    if (!(pin_rim_width >= 0.0 && pin_rim_width < p.radius))
      return fail(fmt::format("pin_rim_width {} m must be in [0, radius {} of pin {})", pin_rim_width, p.radius, i));
  }
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const CalibrationMarker& m = markers[i];
    if (m.id < 0 || m.id > 49 || !std::isfinite(m.x) || !std::isfinite(m.y) || !(m.side > 0.0 && m.side < 1.0))
      return fail(fmt::format("marker {} (id {}, ({}, {}), side {}): id must be 0..49 (DICT_4X4_50), side in (0, 1) m",
                              i, m.id, m.x, m.y, m.side));
  }
  return true;
}

Lighting lighting_at(double t, double amplitude, double gradient_amplitude, double period, std::uint64_t seed) {
  if (!(period > 0.0) || !std::isfinite(period))
    throw std::invalid_argument(fmt::format("lighting period {} s must be > 0", period));
  std::uint64_t s = seed * 0x2545F4914F6CDD1Dull + 99;
  const double p1 = 2.0 * kPi * static_cast<double>(splitmix64(s) >> 11) * 0x1.0p-53;
  const double p2 = 2.0 * kPi * static_cast<double>(splitmix64(s) >> 11) * 0x1.0p-53;
  Lighting l;
  l.gain = 1.0 + amplitude * std::sin(2.0 * kPi * t / period + p1);
  l.gradient = gradient_amplitude * std::sin(2.0 * kPi * t / (1.618 * period) + p2);
  return l;
}

CableCamera::CableCamera(const CameraOptions& camera, const RenderOptions& render)
    : CableCamera(camera, render, TableFixtures{}) {}

CableCamera::CableCamera(const CameraOptions& camera, const RenderOptions& render, const TableFixtures& fixtures)
    : cam_(camera), opt_(render), fix_(fixtures) {
  std::string why;
  if (!cam_.IsValid(&why) || !opt_.IsValid(&why) || !fix_.IsValid(&why)) throw std::invalid_argument(why);
  cx_ = cam_.cx >= 0 ? cam_.cx : 0.5 * (cam_.width - 1);
  cy_ = cam_.cy >= 0 ? cam_.cy : 0.5 * (cam_.height - 1);
  Eigen::Matrix3d nominal;  // columns: camera x, y, z axes in the bench frame
  nominal << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(cam_.rpy_deg[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(cam_.rpy_deg[1] * kDeg, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(cam_.rpy_deg[0] * kDeg, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  R_wc_ = tilt * nominal;
  C_ = Eigen::Vector3d(cam_.position[0], cam_.position[1], cam_.position[2]);
  channels_ = opt_.color ? 3 : 1;

  // Static table-top texture.
  const int w = cam_.width, h = cam_.height;
  cv::RNG rng(opt_.seed * 2654435761ull + 17);
  cv::Mat tex = smooth_noise(rng, w, h, 48) * opt_.background_contrast + smooth_noise(rng, w, h, 6) * 5.0;
  cv::Mat grain(h, w, CV_32F);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 3.0);
  tex += grain;
  for (int y = 0; y < h; ++y) {
    float* row = tex.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double rx = (x - cx_) / (0.5 * w), ry = (y - cy_) / (0.5 * h);
      row[x] = static_cast<float>((opt_.background_level + row[x]) * (1.0 - 0.06 * (rx * rx + ry * ry)));
    }
  }
  if (channels_ == 3) {
    std::vector<cv::Mat> ch(3);
    for (int c = 0; c < 3; ++c) ch[c] = tex * opt_.background_tint[c];
    cv::merge(ch, bg_);
  } else {
    bg_ = tex;
  }
  cv::min(bg_, 255.0, bg_);
  cv::max(bg_, 0.0, bg_);
  bg_base_ = bg_;  // shares the data: without fixtures the frames are unchanged
  if (!fix_.empty()) draw_fixtures();
  if (opt_.blur_sigma_px > 0.0)
    cv::GaussianBlur(bg_, bg_blur_, cv::Size(0, 0), opt_.blur_sigma_px);
  else
    bg_blur_ = bg_.clone();

  gauss_table_.resize(65536);
  cv::Mat g(1, 65536, CV_32F, gauss_table_.data());
  rng.fill(g, cv::RNG::NORMAL, 0.0, 1.0);
  rng_ = opt_.seed * 0x9E3779B97F4A7C15ull + 12345;
}

bool CableCamera::project(const Eigen::Vector3d& world, Eigen::Vector2d* px) const {
  const Eigen::Vector3d pc = R_wc_.transpose() * (world - C_);
  if (pc.z() <= 1e-6) return false;
  *px = Eigen::Vector2d(cam_.focal_px * pc.x() / pc.z() + cx_, cam_.focal_px * pc.y() / pc.z() + cy_);
  return true;
}

void CableCamera::project_centreline(const std::vector<Eigen::Vector2d>& c, std::vector<Eigen::Vector2d>* px) const {
  px->resize(c.size());
  const double zc = 0.5 * opt_.cable_diameter;
  for (size_t i = 0; i < c.size(); ++i)
    if (!project(Eigen::Vector3d(c[i].x(), c[i].y(), zc), &(*px)[i]))
      throw std::invalid_argument(fmt::format("centreline point {} ({:.3f}, {:.3f}) m is behind the camera", i,
                                              c[i].x(), c[i].y()));
}

bool CableCamera::inside_image(const std::vector<Eigen::Vector2d>& px, double margin) const {
  for (const auto& p : px)
    if (p.x() < margin || p.y() < margin || p.x() > cam_.width - 1 - margin || p.y() > cam_.height - 1 - margin)
      return false;
  return true;
}

double CableCamera::diameter_px(const Eigen::Vector2d& q) const {
  const Eigen::Vector3d pc = R_wc_.transpose() * (Eigen::Vector3d(q.x(), q.y(), 0.5 * opt_.cable_diameter) - C_);
  return cam_.focal_px * opt_.cable_diameter / pc.z();
}

void CableCamera::set_lighting(const Lighting& l) {
  if (!(l.gain > 0.0 && l.gain <= 4.0) || !(std::abs(l.gradient) < 1.0))
    throw std::invalid_argument(fmt::format("lighting gain {} must be in (0, 4] and gradient {} within (-1, 1)", l.gain,
                                            l.gradient));
  light_ = l;
}

Eigen::Matrix3d CableCamera::plane_homography(double z) const {
  Eigen::Matrix3d K;
  K << cam_.focal_px, 0.0, cx_, 0.0, cam_.focal_px, cy_, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d Rt = R_wc_.transpose();
  Eigen::Matrix3d M;
  M.col(0) = Rt.col(0);
  M.col(1) = Rt.col(1);
  M.col(2) = Rt * (Eigen::Vector3d(0.0, 0.0, z) - C_);
  return K * M;
}

Eigen::Vector2d CableCamera::pin_center_px(const Pin& pin) const {
  Eigen::Vector2d px;
  if (!project(Eigen::Vector3d(pin.x, pin.y, fix_.pin_height), &px))
    throw std::invalid_argument(fmt::format("pin ({:.3f}, {:.3f}) m is behind the camera", pin.x, pin.y));
  return px;
}

std::array<Eigen::Vector2d, 4> CableCamera::marker_corners_px(const CalibrationMarker& m) const {
  const double a = 0.5 * m.side;
  const Eigen::Vector2d c[4] = {{m.x - a, m.y + a}, {m.x + a, m.y + a}, {m.x + a, m.y - a}, {m.x - a, m.y - a}};
  std::array<Eigen::Vector2d, 4> out;
  for (int k = 0; k < 4; ++k)
    if (!project(Eigen::Vector3d(c[k].x(), c[k].y(), 0.0), &out[k]))
      throw std::invalid_argument(fmt::format("marker {} corner {} is behind the camera", m.id, k));
  return out;
}

void CableCamera::paint_marker(const CalibrationMarker& m, cv::Mat& target) {
  cv::Mat cells;  // 6 x 6, one pixel per cell (border 1 + 4 x 4 bits)
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), m.id, 6, cells, 1);
  // Paper square: the marker plus one white cell on every side (8 x 8 cells).
  const double cell = m.side / 6.0, half = 4.0 * cell;
  const Eigen::Matrix3d H = plane_homography(0.0), Hi = H.inverse();
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d q = H * Eigen::Vector3d(m.x + sx * half, m.y + sy * half, 1.0);
      if (!(q.z() > 0.0)) throw std::invalid_argument(fmt::format("marker {} is behind the camera", m.id));
      x0 = std::min(x0, q.x() / q.z());
      x1 = std::max(x1, q.x() / q.z());
      y0 = std::min(y0, q.y() / q.z());
      y1 = std::max(y1, q.y() / q.z());
    }
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1),
                                cv::Point(static_cast<int>(std::ceil(x1)) + 2, static_cast<int>(std::ceil(y1)) + 2)) &
                       cv::Rect(0, 0, cam_.width, cam_.height);
  constexpr int kSub = 4;
  for (int y = box.y; y < box.y + box.height; ++y) {
    float* row = target.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) {
      double cover = 0.0, sum = 0.0;
      for (int sy = 0; sy < kSub; ++sy)
        for (int sx = 0; sx < kSub; ++sx) {
          const Eigen::Vector3d q = Hi * Eigen::Vector3d(x - 0.5 + (sx + 0.5) / kSub, y - 0.5 + (sy + 0.5) / kSub, 1.0);
          // Cell coordinates on the paper: column from -x, row from +y (the bitmap's top).
          const double u = (q.x() / q.z() - (m.x - half)) / cell, v = ((m.y + half) - q.y() / q.z()) / cell;
          if (u < 0.0 || v < 0.0 || u >= 8.0 || v >= 8.0) continue;
          cover += 1.0;
          const int cu = static_cast<int>(u) - 1, cv_ = static_cast<int>(v) - 1;
          const bool ink = cu >= 0 && cu < 6 && cv_ >= 0 && cv_ < 6 && cells.at<std::uint8_t>(cv_, cu) < 128;
          sum += ink ? fix_.marker_ink : fix_.marker_paper;
        }
      if (cover <= 0.0) continue;
      const double a = cover / (kSub * kSub), level = sum / cover;
      for (int k = 0; k < channels_; ++k) {
        float& v = row[x * channels_ + k];
        v = static_cast<float>(v * (1.0 - a) + a * level);
      }
    }
  }
}

void CableCamera::paint_pin_tops(const cv::Rect& outer, cv::Mat& target) const {
  const Eigen::Matrix3d Hi = plane_homography(fix_.pin_height).inverse();
  for (std::size_t i = 0; i < fix_.pins.size(); ++i) {
    const cv::Rect box = pin_top_box_[i] & outer;
    if (box.area() <= 0) continue;
    const Pin& p = fix_.pins[i];
    // px per m on the top face (local scale at its centre): the coverage ramp is 1 px wide.
    const Eigen::Vector3d pc = R_wc_.transpose() * (Eigen::Vector3d(p.x, p.y, fix_.pin_height) - C_);
    const double scale = cam_.focal_px / pc.z();
    const double r_in = p.radius - fix_.pin_rim_width;
    for (int y = box.y; y < box.y + box.height; ++y) {
      float* row = target.ptr<float>(y - outer.y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        const Eigen::Vector3d q = Hi * Eigen::Vector3d(x, y, 1.0);
        const double d = std::hypot(q.x() / q.z() - p.x, q.y() / q.z() - p.y);
        const double c_out = std::clamp(0.5 + (p.radius - d) * scale, 0.0, 1.0);
        if (c_out <= 0.0) continue;
        const double c_in = std::clamp(0.5 + (r_in - d) * scale, 0.0, 1.0);
        for (int k = 0; k < channels_; ++k) {
          float& v = row[(x - outer.x) * channels_ + k];
          double w = v * (1.0 - c_out) + c_out * fix_.pin_rim_level;
          w = w * (1.0 - c_in) + c_in * fix_.pin_level;
          v = static_cast<float>(w);
        }
      }
    }
  }
}

void CableCamera::draw_fixtures() {
  bg_base_ = bg_.clone();
  for (const auto& m : fix_.markers) paint_marker(m, bg_base_);
  const cv::Rect image(0, 0, cam_.width, cam_.height);
  pin_top_box_.clear();
  constexpr int kRim = 96;
  for (const Pin& p : fix_.pins) {
    std::vector<cv::Point2f> pts;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (double z : {0.0, fix_.pin_height})
      for (int k = 0; k < kRim; ++k) {
        const double a = 2.0 * kPi * k / kRim;
        Eigen::Vector2d px;
        if (!project(Eigen::Vector3d(p.x + p.radius * std::cos(a), p.y + p.radius * std::sin(a), z), &px))
          throw std::invalid_argument(fmt::format("pin ({:.3f}, {:.3f}) m is behind the camera", p.x, p.y));
        pts.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
        if (z > 0.0) {
          x0 = std::min(x0, px.x());
          x1 = std::max(x1, px.x());
          y0 = std::min(y0, px.y());
          y1 = std::max(y1, px.y());
        }
      }
    std::vector<cv::Point2f> hull;
    cv::convexHull(pts, hull, false);
    std::vector<Eigen::Vector2d> wall;
    for (const auto& q : hull) wall.emplace_back(q.x, q.y);
    paint_polygon(wall, fix_.pin_rim_level, image, bg_base_);  // the side wall under the top face
    pin_top_box_.push_back(cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2),
                                    cv::Point(static_cast<int>(std::ceil(x1)) + 3, static_cast<int>(std::ceil(y1)) + 3)) &
                           image);
  }
  bg_ = bg_base_.clone();
  paint_pin_tops(image, bg_);
}

std::vector<Eigen::Vector2d> CableCamera::gripper_silhouette(const std::vector<Eigen::Vector2d>& c, int end) const {
  std::vector<Eigen::Vector2d> hull;
  if (!opt_.draw_grippers || c.size() < 2) return hull;
  const size_t n = c.size();
  const Eigen::Vector2d clamp = end == 0 ? c[0] : c[n - 1];
  const Eigen::Vector2d inward = (end == 0 ? c[1] - c[0] : c[n - 2] - c[n - 1]).normalized();
  const Eigen::Vector2d across(-inward.y(), inward.x());
  std::vector<cv::Point2f> corners;
  for (double a : {opt_.gripper_overlap, opt_.gripper_overlap - opt_.gripper_length})
    for (double b : {-0.5 * opt_.gripper_width, 0.5 * opt_.gripper_width})
      for (double z : {0.0, opt_.gripper_height}) {
        const Eigen::Vector2d q = clamp + a * inward + b * across;
        Eigen::Vector2d px;
        if (!project(Eigen::Vector3d(q.x(), q.y(), z), &px))
          throw std::invalid_argument(fmt::format("gripper corner ({:.3f}, {:.3f}, {:.3f}) m is behind the camera", q.x(),
                                                  q.y(), z));
        corners.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
      }
  std::vector<cv::Point2f> h;
  cv::convexHull(corners, h, /*clockwise=*/false);
  for (const auto& p : h) hull.emplace_back(p.x, p.y);
  return hull;
}

void CableCamera::paint_polygon(const std::vector<Eigen::Vector2d>& poly, double level, const cv::Rect& outer,
                                cv::Mat& target) {
  const size_t n = poly.size();
  if (n < 3) return;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, area2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    x0 = std::min(x0, poly[i].x());
    y0 = std::min(y0, poly[i].y());
    x1 = std::max(x1, poly[i].x());
    y1 = std::max(y1, poly[i].y());
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % n];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  const double orient = area2 >= 0.0 ? 1.0 : -1.0;  // inside = left of every edge for positive orientation
  // Edge vectors and lengths once per polygon, not per pixel (the same values, the same per-pixel
  // expression below).
  edges_.clear();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e = poly[(i + 1) % n] - poly[i];
    const double len = e.norm();
    if (len < 1e-12) continue;
    edges_.push_back({poly[i].x(), poly[i].y(), e.x(), e.y(), len});
  }
  const int bx0 = std::max(outer.x, static_cast<int>(std::floor(x0)) - 1);
  const int bx1 = std::min(outer.x + outer.width - 1, static_cast<int>(std::ceil(x1)) + 1);
  const int by0 = std::max(outer.y, static_cast<int>(std::floor(y0)) - 1);
  const int by1 = std::min(outer.y + outer.height - 1, static_cast<int>(std::ceil(y1)) + 1);
  for (int y = by0; y <= by1; ++y) {
    float* row = target.ptr<float>(y - outer.y);
    for (int x = bx0; x <= bx1; ++x) {
      double d = 1e300;  // signed distance to the nearest edge, > 0 inside
      for (const Edge& e : edges_) d = std::min(d, orient * (e.ex * (y - e.py) - e.ey * (x - e.px)) / e.len);
      const double c = std::clamp(0.5 + d, 0.0, 1.0);
      if (c <= 0.0) continue;
      for (int k = 0; k < channels_; ++k) {
        float& v = row[(x - outer.x) * channels_ + k];
        v = static_cast<float>(v * (1.0 - c) + c * level);
      }
    }
  }
}

void CableCamera::render(const std::vector<Eigen::Vector2d>& centreline_m, cv::Mat* out) {
  one_cable_[0] = &centreline_m;  // a member: no allocation per frame
  render(one_cable_, out);
}

void CableCamera::render_uniform(int level, cv::Mat* out) const {
  if (level < 0 || level > 255) throw std::invalid_argument(fmt::format("render_uniform: level {} not in 0..255", level));
  out->create(cam_.height, cam_.width, channels_ == 3 ? CV_8UC3 : CV_8UC1);
  out->setTo(cv::Scalar::all(level));
}

void CableCamera::render(const std::vector<const std::vector<Eigen::Vector2d>*>& cables, cv::Mat* out) {
  const size_t m = cables.size();
  if (cables_px_.size() < m) {
    cables_px_.resize(m);
    cables_rad_.resize(m);
  }
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, rmax = 0.0;
  for (size_t c = 0; c < m; ++c) {
    const auto& centreline_m = *cables[c];
    if (centreline_m.size() < 2)
      throw std::invalid_argument(fmt::format("CableCamera::render: centreline {} needs >= 2 points", c));
    project_centreline(centreline_m, &cables_px_[c]);
    auto& rad = cables_rad_[c];
    rad.resize(centreline_m.size());
    for (size_t i = 0; i < centreline_m.size(); ++i) {
      rad[i] = 0.5 * diameter_px(centreline_m[i]);
      rmax = std::max(rmax, rad[i]);
    }
    for (const auto& p : cables_px_[c]) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
  }
  grippers_px_.clear();
  if (opt_.draw_grippers && m > 0)  // the held cable's two clamps (garbage frames' intruders are loose)
    for (int end : {0, 1}) {
      grippers_px_.push_back(gripper_silhouette(*cables[0], end));
      for (const auto& p : grippers_px_.back()) {
        x0 = std::min(x0, p.x());
        y0 = std::min(y0, p.y());
        x1 = std::max(x1, p.x());
        y1 = std::max(y1, p.y());
      }
    }
  begin_frame();  // frame_ = the blurred background (only the last drawn patch is restored)
  // Bounding box of all cables with the blur margin, clipped to the image.
  const int pad = static_cast<int>(std::ceil(rmax)) + 2;
  const auto [inner, outer] = dirty_patch(m > 0, x0, y0, x1, y1, pad, opt_.blur_sigma_px,
                                          cv::Rect(0, 0, cam_.width, cam_.height));
  if (inner.area() > 0) {
    cov_.create(outer.size(), CV_32F);
    shade_.create(outer.size(), CV_32F);
    cov_.setTo(0.0f);
    shade_.setTo(0.0f);
    for (size_t c = 0; c < m; ++c) draw_coverage(cables_px_[c], cables_rad_[c], outer);
    bg_base_(outer).copyTo(roi_);
    for (int y = 0; y < outer.height; ++y) {
      const float* crow = cov_.ptr<float>(y);
      const float* srow = shade_.ptr<float>(y);
      float* row = roi_.ptr<float>(y);
      for (int x = 0; x < outer.width; ++x) {
        const float c = crow[x];
        if (c <= 0.0f) continue;
        for (int k = 0; k < channels_; ++k) {
          const double albedo = channels_ == 3 ? opt_.cable_bgr[k]
                                               : (opt_.cable_bgr[0] + opt_.cable_bgr[1] + opt_.cable_bgr[2]) / 3.0;
          float& v = row[x * channels_ + k];
          v = static_cast<float>(v * (1.0 - c) + c * std::min(255.0, albedo * srow[x]));
        }
      }
    }
    if (!fix_.pins.empty()) paint_pin_tops(outer, roi_);  // pin tops over the cable (bg_ = bg_base_ + tops)
    for (const auto& g : grippers_px_) paint_polygon(g, opt_.gripper_level, outer);  // jaws over the cable
    if (opt_.blur_sigma_px > 0.0) cv::GaussianBlur(roi_, roi_, cv::Size(0, 0), opt_.blur_sigma_px);
    const cv::Rect in_roi(inner.x - outer.x, inner.y - outer.y, inner.width, inner.height);
    roi_(in_roi).copyTo(frame_(inner));
    drawn_ = inner;
  }
  add_noise_and_quantise(frame_, out);
}

void CableCamera::render_regions(const std::vector<std::vector<Eigen::Vector2d>>& regions_m, double level, cv::Mat* out) {
  if (!(level >= 0.0 && level <= 255.0))
    throw std::invalid_argument(fmt::format("render_regions: level {} not in 0..255", level));
  constexpr int kShift = 8;  // fillPoly's fractional bits
  std::vector<std::vector<Eigen::Vector2d>> px(regions_m.size());
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (size_t r = 0; r < regions_m.size(); ++r) {
    if (regions_m[r].size() < 3)
      throw std::invalid_argument(fmt::format("render_regions: region {} has {} points (>= 3)", r, regions_m[r].size()));
    px[r].resize(regions_m[r].size());
    for (size_t i = 0; i < regions_m[r].size(); ++i) {
      if (!project(Eigen::Vector3d(regions_m[r][i].x(), regions_m[r][i].y(), 0.0), &px[r][i]))
        throw std::invalid_argument(fmt::format("render_regions: region {} point {} is behind the camera", r, i));
      x0 = std::min(x0, px[r][i].x());
      y0 = std::min(y0, px[r][i].y());
      x1 = std::max(x1, px[r][i].x());
      y1 = std::max(y1, px[r][i].y());
    }
  }
  begin_frame();  // frame_ = the blurred background (only the last drawn patch is restored)
  const auto [inner, outer] = dirty_patch(!regions_m.empty(), x0, y0, x1, y1, /*pad=*/2, opt_.blur_sigma_px,
                                          cv::Rect(0, 0, cam_.width, cam_.height));
  if (inner.area() > 0) {
    // Coverage: 1 inside, 0 outside, and within 3 px of an edge 0.5 + the signed distance of
    // the pixel centre to the polygon (px; exact area coverage for a straight edge).
    cov_.create(outer.size(), CV_32F);
    cov_.setTo(0.0f);
    for (const auto& poly : px) {
      std::vector<cv::Point> ipoly;
      std::vector<cv::Point2f> fpoly;
      for (const auto& p : poly) {
        ipoly.emplace_back(static_cast<int>(std::lround((p.x() - outer.x) * (1 << kShift))),
                           static_cast<int>(std::lround((p.y() - outer.y) * (1 << kShift))));
        fpoly.emplace_back(static_cast<float>(p.x() - outer.x), static_cast<float>(p.y() - outer.y));
      }
      cv::Mat mask(outer.size(), CV_8U, cv::Scalar(0)), band_in, band_out;
      cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{ipoly}, cv::Scalar(1), cv::LINE_8, kShift);
      cv::dilate(mask, band_out, cv::Mat(), cv::Point(-1, -1), 3);
      cv::erode(mask, band_in, cv::Mat(), cv::Point(-1, -1), 3);
      const detail::EdgeBandDistance distance(fpoly, outer.height);
      for (int y = 0; y < outer.height; ++y) {
        const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
        const std::uint8_t* bo = band_out.ptr<std::uint8_t>(y);
        const std::uint8_t* bi = band_in.ptr<std::uint8_t>(y);
        float* c = cov_.ptr<float>(y);
        for (int x = 0; x < outer.width; ++x) {
          float v = static_cast<float>(m[x]);
          if (bo[x] != bi[x])
            v = static_cast<float>(std::clamp(0.5 + distance(x, y), 0.0, 1.0));
          c[x] = std::max(c[x], v);
        }
      }
    }
    bg_base_(outer).copyTo(roi_);
    for (int y = 0; y < outer.height; ++y) {
      const float* crow = cov_.ptr<float>(y);
      float* row = roi_.ptr<float>(y);
      for (int x = 0; x < outer.width; ++x) {
        const float c = crow[x];
        if (c <= 0.0f) continue;
        for (int k = 0; k < channels_; ++k) {
          float& v = row[x * channels_ + k];
          v = static_cast<float>(v * (1.0 - c) + c * level);
        }
      }
    }
    if (!fix_.pins.empty()) paint_pin_tops(outer, roi_);
    if (opt_.blur_sigma_px > 0.0) cv::GaussianBlur(roi_, roi_, cv::Size(0, 0), opt_.blur_sigma_px);
    const cv::Rect in_roi(inner.x - outer.x, inner.y - outer.y, inner.width, inner.height);
    roi_(in_roi).copyTo(frame_(inner));
    drawn_ = inner;
  }
  add_noise_and_quantise(frame_, out);
}

void CableCamera::draw_coverage(const std::vector<Eigen::Vector2d>& px, const std::vector<double>& rad_px,
                                const cv::Rect& outer) {
  const size_t n = px.size();
  const double rmax = *std::max_element(rad_px.begin(), rad_px.end());
  // End caps: points and inward tangents at both clamp points.
  const Eigen::Vector2d cap0 = px[0], cap1 = px[n - 1];
  const Eigen::Vector2d dir0 = (px[1] - px[0]).normalized(), dir1 = (px[n - 2] - px[n - 1]).normalized();
  const double cap_r2 = 4.0 * (rmax + 2.0) * (rmax + 2.0);
  for (size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Vector2d a = px[i], b = px[i + 1];
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm(), len = std::sqrt(len2);
    if (len < 1e-9) continue;
    const double ra = rad_px[i], rb = rad_px[i + 1], rr = std::max(ra, rb) + 1.5;
    const int bx0 = std::max(outer.x, static_cast<int>(std::floor(std::min(a.x(), b.x()) - rr)));
    const int bx1 = std::min(outer.x + outer.width - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + rr)));
    const int by0 = std::max(outer.y, static_cast<int>(std::floor(std::min(a.y(), b.y()) - rr)));
    const int by1 = std::min(outer.y + outer.height - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + rr)));
    for (int y = by0; y <= by1; ++y) {
      float* crow = cov_.ptr<float>(y - outer.y);
      float* srow = shade_.ptr<float>(y - outer.y);
      for (int x = bx0; x <= bx1; ++x) {
        const Eigen::Vector2d ap(x - a.x(), y - a.y());
        const double t_raw = ap.dot(ab) / len2;
        const double t = std::clamp(t_raw, 0.0, 1.0);
        const double r = ra + t * (rb - ra);
        const double dist = (ap - t * ab).norm();  // round joins between segments
        // Flat caps at the clamp points: every segment is cut by the half-planes through
        // the end points normal to the end tangents (antialiased), near those ends.
        double cap = 1.0;
        const Eigen::Vector2d p(x, y);
        if ((p - cap0).squaredNorm() < cap_r2) cap = std::min(cap, std::clamp(0.5 + (p - cap0).dot(dir0), 0.0, 1.0));
        if ((p - cap1).squaredNorm() < cap_r2) cap = std::min(cap, std::clamp(0.5 + (p - cap1).dot(dir1), 0.0, 1.0));
        const double c = std::clamp(r - dist + 0.5, 0.0, 1.0) * cap;
        if (c > crow[x - outer.x]) {
          crow[x - outer.x] = static_cast<float>(c);
          const double q = std::min(dist / r, 1.0);
          srow[x - outer.x] = static_cast<float>(0.7 + 0.5 * (1.0 - q * q));
        }
      }
    }
  }
}

void CableCamera::add_noise_and_quantise(const cv::Mat& signal, cv::Mat* out) {
  out->create(cam_.height, cam_.width, channels_ == 3 ? CV_8UC3 : CV_8UC1);
  float sd_lut[256];
  for (int i = 0; i < 256; ++i)
    sd_lut[i] = static_cast<float>(std::sqrt(opt_.noise_sd * opt_.noise_sd + opt_.shot_noise_gain * i));
  const int row_len = cam_.width * channels_;
  // Lighting: gain per image column, the same for every row (one multiply per sample).
  const bool lit = light_.gain != 1.0 || light_.gradient != 0.0;
  if (lit) {
    column_gain_.resize(static_cast<std::size_t>(row_len));
    for (int x = 0; x < row_len; ++x) {
      const double xn = (x / channels_ - cx_) / (0.5 * cam_.width);
      column_gain_[static_cast<std::size_t>(x)] = static_cast<float>(light_.gain * (1.0 + light_.gradient * xn));
    }
  }
  const float* gain = lit ? column_gain_.data() : nullptr;
#ifdef PLIANT_CABLE_CAMERA_AVX2
  const bool simd = opt_.simd && cpu_has_avx2();
#else
  const bool simd = false;
#endif
  for (int y = 0; y < cam_.height; ++y) {
    const float* s = signal.ptr<float>(y);
    std::uint8_t* o = out->ptr<std::uint8_t>(y);
#ifdef PLIANT_CABLE_CAMERA_AVX2
    if (simd) {
      noise_row_avx2(s, gain, o, row_len, rng_, sd_lut, gauss_table_.data());
      continue;
    }
#endif
    (void)simd;
    noise_row_scalar(s, gain, o, 0, row_len, rng_, sd_lut, gauss_table_.data());
  }
}

void CableCamera::begin_frame() {
  if (frame_.size() != bg_blur_.size() || frame_.type() != bg_blur_.type()) {
    bg_blur_.copyTo(frame_);
  } else if (drawn_.area() > 0) {
    bg_blur_(drawn_).copyTo(frame_(drawn_));
  }
  drawn_ = cv::Rect();
}

cv::Mat render_routing_frame(const CameraOptions& camera, const RenderOptions& render, const TableFixtures& fixtures,
                             const std::vector<Eigen::Vector2d>& centreline_m, const Lighting& light) {
  CableCamera cam(camera, render, fixtures);
  cam.set_lighting(light);
  cv::Mat out;
  if (centreline_m.empty())
    cam.render(std::vector<const std::vector<Eigen::Vector2d>*>{}, &out);
  else
    cam.render(centreline_m, &out);
  return out;
}

}  // namespace pliant::hwsim
