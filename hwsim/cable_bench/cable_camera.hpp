#pragma once
// Synthetic overhead camera of the cable bench (pure OpenCV/Eigen, no DDS).
//
// Pinhole camera (no lens distortion) at a fixed pose above the bench plane z = 0. The
// pipeline downstream is uncalibrated: nothing but the bench and the truth metrics knows this
// pose. The cable is a tube of diameter D lying on the plane, so its axis is at height D/2;
// the "true projected centreline" is the projection of that axis.
//
// Image formation, per frame:
//   1. background: a static procedural texture (seeded): smooth blotches, finer mottling,
//      static grain and a mild vignette, mean `background_level` (a light table top);
//   2. cable: the projected axis polyline swept by a disc of the local projected diameter
//      f D / depth (flat caps at the clamp points, round joins), antialiased coverage, a
//      symmetric diffuse shading across the tube (darker at the silhouette);
//   3. optics: Gaussian blur of sigma `blur_sigma_px`;
//   3a. grippers (draw_grippers): each clamp is a box of gripper_length x gripper_width x
//      gripper_height (m) along the cable's end tangent, holding the last gripper_overlap (m)
//      of the cable; drawn as the antialiased silhouette of the box (its 8 corners
//      projected, convex hull) in gripper_level DN over the cable: it occludes the cable's
//      ends exactly as jaws do, so the visible cable ends at the jaw's edge, not at the
//      clamp point (the truth contour still runs to the clamp points);
//   4. lighting: the signal is multiplied by g(x) = gain * (1 + gradient * x_n), x_n in
//      [-1, 1] from the left to the right image edge (set_lighting; lighting_at gives the
//      bench's slow drift);
//   5. sensor: Gaussian read noise `noise_sd` DN plus shot noise of variance
//      `shot_noise_gain` * signal (DN^2), fresh each frame; quantised to 8 bits.
// mono8 or bgr8 (OpenCV channel order). The blur is applied to the cable's bounding box only
// (the background is pre-blurred once): exact, because the blur is linear and the box has a
// margin of 4 sigma.
//
// Frames: bench frame (x, y in the plane, z up, m). Camera frame: x right, y down, z along
// the optical axis. Nominal camera: looking straight down, image x = bench x, image y = -bench
// y; the actual rotation is R = Rz(yaw) Ry(pitch) Rx(roll) * nominal (world axes).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pliant::hwsim {

struct CameraOptions {
  int width = 1936;                  ///< px (the thesis's AVT camera)
  int height = 1456;                 ///< px
  double focal_px = 2000.0;          ///< px, fx = fy
  double cx = -1.0, cy = -1.0;       ///< px principal point; < 0: image centre
  std::array<double, 3> position{0.015, -0.02, 0.85};  ///< m, camera centre in the bench frame
  std::array<double, 3> rpy_deg{3.0, -6.0, 8.0};       ///< deg, roll pitch yaw of the tilt
  bool IsValid(std::string* why) const;
};

struct RenderOptions {
  double cable_diameter = 0.00766;   ///< m (thesis's thick cable 7.66 mm; thin 5.88 mm)
  bool color = false;                ///< false: mono8, true: bgr8
  std::array<double, 3> cable_bgr{32.0, 30.0, 28.0};       ///< cable albedo (DN), bgr8; mono: mean
  double background_level = 185.0;   ///< DN, mean of the table top
  double background_contrast = 14.0; ///< DN, SD of the blotches (mottling and grain are 5 and 3 DN)
  std::array<double, 3> background_tint{0.92, 1.0, 1.06};  ///< bgr8: per-channel factor
  double blur_sigma_px = 1.0;        ///< px, optics; 0 = none
  double noise_sd = 2.0;             ///< DN, read noise
  double shot_noise_gain = 0.02;     ///< DN^2 per DN of signal
  std::uint64_t seed = 1;            ///< texture and noise
  // Grippers (3a). Off by default in the library (the extractor's accuracy tests compare with
  // the whole axis); the bench component draws them by default.
  bool draw_grippers = false;
  double gripper_length = 0.06;      ///< m, along the end tangent (jaw body)
  double gripper_width = 0.04;       ///< m, across the cable
  double gripper_height = 0.03;      ///< m, top face above the bench plane
  double gripper_overlap = 0.015;    ///< m of cable inside the jaws (from the clamp point inwards)
  double gripper_level = 205.0;      ///< DN, grey level of the jaws (anodised aluminium)
  /// The sensor pass (5) with AVX2 when the CPU has it; false: the scalar pass. Both give the
  /// same frames byte for byte (test_cable_camera_frames.cpp); a switch for that test.
  bool simd = true;
  bool IsValid(std::string* why) const;
};

/// A pin (fixture) of the routing bench: a vertical cylinder standing on the table.
struct Pin {
  double x = 0.0;       ///< m, centre in the bench plane
  double y = 0.0;       ///< m
  double radius = 0.01; ///< m
};

/// A printed ArUco calibration marker lying flat on the table (cv::aruco DICT_4X4_50).
/// Orientation: the bitmap's top row towards bench +y, its left column towards bench -x, so
/// corner 0..3 (ArUco's order: top-left, top-right, bottom-right, bottom-left) are
/// (x - s/2, y + s/2), (x + s/2, y + s/2), (x + s/2, y - s/2), (x - s/2, y - s/2), s = side.
/// It is printed on a white paper square one cell (s / 6) wider on every side (the quiet zone).
struct CalibrationMarker {
  int id = 0;          ///< 0..49
  double x = 0.0;      ///< m, marker centre in the bench plane
  double y = 0.0;      ///< m
  double side = 0.04;  ///< m, side of the black outer border
};

/// The routing bench's camera: the cable bench's camera (same resolution, focal length and
/// tilt) mounted higher and further to -x/-y, (-0.10, -0.06, 0.95) m, so that the whole
/// calibration plate below (paper squares included) is in view with >= 140 px margin (the
/// shape-servo pose sees only x >= -0.25 m at y = -0.3 m: marker 0 would be cut off). The
/// bench uses it when it has pins and `camera_pose` is not given. Truth: the chain never
/// gets it.
CameraOptions routing_camera_options();

/// The routing bench's default calibration plate: ids 0..3 anticlockwise from bench (-x, -y):
/// 0 (-0.30, -0.21), 1 (0.30, -0.21), 2 (0.30, 0.21), 3 (-0.30, 0.21), side 0.04 m.
std::vector<CalibrationMarker> default_calibration_markers();

/// Static things on the table (the routing bench): pins and calibration markers. Empty (the
/// default): the frames are exactly those of the plain cable bench.
///  - Pin: a vertical cylinder of `pin_height` (top face at that height). Drawn as its side
///    wall (convex hull of the projected top and bottom circles, `pin_rim_level`) under its
///    top face: a disc at `pin_level` with a darker rim ring `pin_rim_width` wide at
///    `pin_rim_level`, antialiased (analytic coverage through the plane homography at
///    z = pin_height). The cable lies at table level: it is drawn over the side wall, and the
///    top face is drawn over the cable (it occludes the cable only where it overhangs it).
///  - Marker: its 6 x 6 cell bitmap (cv::aruco::drawMarker, border 1) on its paper square,
///    warped through the table plane's homography (each pixel supersampled 4 x 4 through the
///    inverse homography: area coverage), ink `marker_ink` DN, paper `marker_paper` DN.
/// Pins and markers get the same blur, lighting and noise as the rest of the frame.
struct TableFixtures {
  std::vector<Pin> pins;
  double pin_height = 0.03;      ///< m, top face above the table, in (0, 0.3)
  double pin_level = 150.0;      ///< DN, grey of the top face
  double pin_rim_level = 95.0;   ///< DN, grey of the rim ring and the side wall
  double pin_rim_width = 0.0015; ///< m, width of the top face's rim ring (< radius)
  std::vector<CalibrationMarker> markers;
  double marker_ink = 30.0;      ///< DN
  double marker_paper = 235.0;   ///< DN
  bool empty() const { return pins.empty() && markers.empty(); }
  bool IsValid(std::string* why) const;
};

/// Slow lighting variation (4) at time t (s): gain = 1 + amplitude sin(2 pi t / period + p1),
/// gradient = gradient_amplitude sin(2 pi t / (1.618 period) + p2), phases p1, p2 from seed.
/// |gain - 1| <= amplitude, |gradient| <= gradient_amplitude at every t; both 0 amplitudes:
/// constant light. period > 0 (std::invalid_argument otherwise).
struct Lighting {
  double gain = 1.0;
  double gradient = 0.0;
};
Lighting lighting_at(double t, double amplitude, double gradient_amplitude, double period, std::uint64_t seed);

class CableCamera {
 public:
  /// Throws std::invalid_argument with the option's message on bad options.
  CableCamera(const CameraOptions& camera, const RenderOptions& render);
  /// With pins and calibration markers on the table (TableFixtures; drawn into the static
  /// background once, the pins' top faces again over the cable in every frame).
  CableCamera(const CameraOptions& camera, const RenderOptions& render, const TableFixtures& fixtures);

  /// Projects a bench point (m) to pixels; false if it is behind the camera.
  bool project(const Eigen::Vector3d& world, Eigen::Vector2d* px) const;
  /// Projects a centreline in the plane (m) at the cable axis height D/2 to pixels.
  void project_centreline(const std::vector<Eigen::Vector2d>& centreline_m, std::vector<Eigen::Vector2d>* px) const;
  /// True if every point of the projected centreline is at least margin_px inside the image.
  bool inside_image(const std::vector<Eigen::Vector2d>& centreline_px, double margin_px) const;
  /// Projected cable diameter (px) at a plane point.
  double diameter_px(const Eigen::Vector2d& plane_point_m) const;

  /// Renders one frame of the cable whose centreline (>= 2 points, m, ordered, in the plane)
  /// is given. The grippers (draw_grippers) are drawn at its two ends along its end
  /// tangents, i.e. at the gripper poses (gripper theta = cable tangent at the clamp); pins
  /// and markers (TableFixtures) as described there. `out` becomes CV_8UC1 (mono) or CV_8UC3 (bgr) of width x height; its buffer is
  /// reused across calls. Points behind the camera throw std::invalid_argument.
  void render(const std::vector<Eigen::Vector2d>& centreline_m, cv::Mat* out);
  /// The same with any number of cables (0: the table alone, with noise); each centreline
  /// >= 2 points. Used for the bench's garbage frames (frame_faults.hpp).
  void render(const std::vector<const std::vector<Eigen::Vector2d>*>& cables, cv::Mat* out);
  /// Every pixel = level (0..255, else std::invalid_argument), no noise: a black or blank
  /// frame as a grabber delivers it.
  void render_uniform(int level, cv::Mat* out) const;
  /// Flat filled regions lying on the table (z = 0) instead of a cable (the dough bench's
  /// overhead camera): each region a closed simple polygon (m, >= 3 points, either
  /// orientation, the last point not repeated) in `level` DN (every channel), painted over the
  /// table texture with antialiased coverage (within 3 px of an edge: 0.5 + the pixel centre's
  /// signed distance to the projected polygon, exact for straight edges), then the same blur, lighting and noise as a cable frame; fixtures stay in the
  /// background. Throws std::invalid_argument for a polygon of < 3 points, a point behind the
  /// camera or a level outside 0..255.
  void render_regions(const std::vector<std::vector<Eigen::Vector2d>>& regions_m, double level, cv::Mat* out);
  /// Lighting of the next frames (4); gain in (0, 4], |gradient| < 1, else std::invalid_argument.
  void set_lighting(const Lighting& l);
  const Lighting& lighting() const { return light_; }
  /// Projected silhouette (px, convex, counter-clockwise in image coordinates) of the gripper
  /// holding end `end` (0: first point, 1: last) of the centreline; empty if draw_grippers is off.
  std::vector<Eigen::Vector2d> gripper_silhouette(const std::vector<Eigen::Vector2d>& centreline_m, int end) const;

  /// Truth for tests (the chain never gets these): the homography bench plane point (x, y) at
  /// height z (m) -> pixel (homogeneous), the image of a pin's top-face centre (its disc's
  /// centre in the frame, px), and a marker's 4 corners (px, ArUco order, see
  /// CalibrationMarker).
  Eigen::Matrix3d plane_homography(double z) const;
  Eigen::Vector2d pin_center_px(const Pin& pin) const;
  std::array<Eigen::Vector2d, 4> marker_corners_px(const CalibrationMarker& marker) const;
  const TableFixtures& fixtures() const { return fix_; }

  const CameraOptions& camera() const { return cam_; }
  const RenderOptions& options() const { return opt_; }
  /// Camera -> bench rotation and camera centre (for tests and docs).
  const Eigen::Matrix3d& rotation() const { return R_wc_; }

 private:
  void add_noise_and_quantise(const cv::Mat& signal, cv::Mat* out);
  // frame_ := bg_blur_, restoring only the patch the previous frame drew (drawn_).
  void begin_frame();
  // Antialiased coverage and shading of one projected cable into cov_ / shade_ (max).
  void draw_coverage(const std::vector<Eigen::Vector2d>& px, const std::vector<double>& rad_px, const cv::Rect& outer);
  // Paints a convex polygon (px) in `level` DN, antialiased, over `target` (whose origin in
  // the image is outer.tl(), clipped to outer).
  void paint_polygon(const std::vector<Eigen::Vector2d>& poly, double level, const cv::Rect& outer, cv::Mat& target);
  void paint_polygon(const std::vector<Eigen::Vector2d>& poly, double level, const cv::Rect& outer) {
    paint_polygon(poly, level, outer, roi_);
  }
  // Fixtures into the background (constructor): markers, pin walls (bg_base_), pin tops (bg_).
  void draw_fixtures();
  // Antialiased top faces of the pins over `target` (origin outer.tl()).
  void paint_pin_tops(const cv::Rect& outer, cv::Mat& target) const;
  void paint_marker(const CalibrationMarker& m, cv::Mat& target);

  CameraOptions cam_;
  RenderOptions opt_;
  Eigen::Matrix3d R_wc_;
  Eigen::Vector3d C_;
  double cx_, cy_;
  int channels_;
  TableFixtures fix_;
  cv::Mat bg_;       // CV_32FC(channels) unblurred background
  cv::Mat bg_base_;  // the same without the pins' top faces (= bg_ without fixtures)
  std::vector<cv::Rect> pin_top_box_;  // px, bounding box of each pin's top face
  cv::Mat bg_blur_;  // blurred background
  cv::Mat frame_;    // CV_32FC(channels) working frame: bg_blur_ outside drawn_
  cv::Rect drawn_;   // the patch of frame_ the last render drew (empty: frame_ = bg_blur_)
  cv::Mat roi_;      // working ROI
  cv::Mat cov_;      // CV_32F coverage, CV_32F shading
  cv::Mat shade_;
  std::vector<float> gauss_table_;  // 65536 standard normal draws
  std::uint64_t rng_;
  std::vector<const std::vector<Eigen::Vector2d>*> one_cable_{nullptr};
  std::vector<std::vector<Eigen::Vector2d>> cables_px_;
  std::vector<std::vector<double>> cables_rad_;
  std::vector<std::vector<Eigen::Vector2d>> grippers_px_;
  Lighting light_;
  std::vector<float> column_gain_;
  struct Edge {
    double px, py, ex, ey, len;  // start point, edge vector, its length (px)
  };
  std::vector<Edge> edges_;  // paint_polygon's, kept: no allocation per frame
};

/// One frame of the routing bench, for tests of the pipeline (e.g. fixture_localizer): the
/// cable `centreline_m` (m, F end first, >= 2 points; empty: no cable) held by the grippers
/// at its ends, the pins and markers of `fixtures`, lighting `light`, noise seeded by
/// render.seed. The same as constructing a CableCamera(camera, render, fixtures) and calling
/// set_lighting + render (which is cheaper for several frames: the background is built once).
cv::Mat render_routing_frame(const CameraOptions& camera, const RenderOptions& render, const TableFixtures& fixtures,
                             const std::vector<Eigen::Vector2d>& centreline_m, const Lighting& light = {});

}  // namespace pliant::hwsim
