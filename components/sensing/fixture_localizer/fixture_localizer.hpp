#pragma once
// Fixture localizer (pure OpenCV, no DDS): the cable-routing bench's camera frame -> the pins,
// the cable and the cable's contact with each pin, in bench metres (seed 001 §6.8, the contact
// detector and contact localisation of Fig. 6.14). README.md is the long form.
//
// Per frame (CV_8UC1 or CV_8UC3; frames whose size differs from the calibrated one restart the
// calibration):
//   0. frame check: a nearly uniform frame (SD < 3 DN: lens cap, blank, saturated) -> kRejected.
//   1. calibration: ArUco markers (DICT_4X4_50) of the plate `markers` (id, centre, side in the
//      bench plane). >= 3 design markers seen: the corner order of each marker is taken from
//      the map of the marker centres (so the print's rotation need not be known), then
//      cv::findHomography on all their corners (bench plane z = 0 -> px); RMS corner residual
//      > max_marker_rms_px -> kNoCalibration. 1-2 markers seen: the kept homography is
//      confirmed if they reproject within max_marker_rms_px, else it is dropped (the camera
//      moved). None: the kept homography is used while its last confirmation is at most
//      calibration_max_age_s old (frame time), then kNoCalibration. Once calibrated the
//      markers are searched every marker_period-th frame only, around their predicted quads
//      (small crops; the whole frame when fewer than 3 turn up); the frames between use the
//      kept homography, and the mask of step 3 the quads of the markers last seen.
//      The focal length is estimated from the homography (square pixels, principal point at
//      the image centre: the two orthonormality constraints of Zhang's method, least squares)
//      and the homography decomposed into the camera pose: that gives the homography of the
//      plane at any height h above the table (H_h = K [r1 r2 t + h r3]), used for the pins'
//      top faces (pin_height) and the cable's axis (D/2, D measured from the cable's apparent
//      width). When the estimate fails (f outside [0.2, 20] x image width, e.g. an exactly
//      fronto-parallel view) every height uses the table homography (view.height_corrected
//      false).
//   2. pins: first frame (or after a pin was lost) candidates on the half-resolution frame:
//      regions of pin-top grey (between the cable's gray_threshold + 10 DN and the table's
//      median - 15 DN: the top face is mid-grey inside its darker rim) that are discs (area >=
//      75 % of the enclosing circle's) in the radius range pin_radius_min..max (m, converted
//      with the homography's scale), candidates inside marker quads dropped; then every frame each pin
//      is refined at full resolution: 72 rays from the centre, the sub-pixel position of the
//      strongest radial gradient near the radius (parabola through the peak), a geometric
//      circle fit (Kasa, then Gauss-Newton), residuals beyond max(3 x 1.48 MAD, 0.7 px)
//      trimmed, a second pass within 3 px of the first circle (the innermost edge of >= 8 DN/px
//      is taken: a rim ring's inner edge is the top face's only edge visible all round; the
//      rim's width, where its outer edge shows, is added back for the radius). Checks: edges on >= 60 % of the
//      rays, RMS residual <= max_pin_residual_px, radius within the range, flat interior
//      (SD <= 12 DN, mean above the cable's threshold). Fewer than expected_pins -> kPinOccluded
//      naming which pin (by its number in the last good view); more -> kRejected. expected_pins
//      -1: any number >= 1 (none found -> kPinOccluded); the first good search's count is then
//      expected until reset() (a pin lost later is named as above). Pins are
//      numbered by increasing bench x (ties, within 2 mm: increasing y).
//   3. cable: a copy of the frame with the detected markers and the pins' discs filled with the
//      local table level (and every cable-dark piece lying wholly within a pin's outline: the
//      base's dark edge, which would push the pipeline out of its tracked ROI) goes through the camera_contours pipeline (ContourExtractor); the
//      centreline is mapped to the bench plane at the axis height and ordered F (left gripper)
//      to M by the gripper readback (the assignment with the smaller sum of end-to-gripper
//      distances; a margin < 1 cm -> kCableNotFound "ends ambiguous"); an end farther than
//      max_end_distance from its gripper -> kRejected. No readback yet -> kCableNotFound.
//   4. contacts (contacts_along): per pin, the points of the centreline within
//      R + a + contact_tolerance of the centre (R pin radius, a = D/2); the longest run of
//      such points at least min_contact_length long is the contact (the band widens by half the
//      cable width the pin's top face hides at the point's bearing, where it overhangs the cable:
//      there the visible strip's centre lies outwards of the axis). psi = |angle swept at the
//      pin centre by the run| - 2 acos(rho / (rho + tol)), rho = R + a (the band reaches that
//      far beyond the true contact ends along a cable that leaves the pin straight), >= 0;
//      side = sign of the mean cross product tangent x (centre - point) over the run (+1: pin
//      on the left walking F->M, the cable turns anticlockwise); arc_start = arc length from F
//      (the F gripper's pose to the first visible point, then along the centreline) to the
//      run's start plus the lead-in rho tan(acos(rho / (rho + tol))).
// Quality precedence: kRejected (bad frame) > kNoCalibration > kPinOccluded > kCableNotFound >
// kRejected (consistency); the reason lists every failure. Nothing here throws on a frame.

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sensing/camera_contours/contour_extractor.hpp"

namespace pliant::sensing {

/// One marker of the calibration plate: ArUco id, centre in the bench plane (m), side (m).
struct MarkerDesign {
  int id = 0;
  cv::Point2d center;
  double side = 0.04;
};

/// The plate from the flat list "id x y side" per marker (the `markers` parameter). Throws
/// std::invalid_argument naming the entry: length not a multiple of 4, id outside 0..49 or
/// repeated, side <= 0, a non-finite value, fewer than 3 markers.
std::vector<MarkerDesign> parse_marker_design(const std::vector<double>& flat);
/// The contract's default plate: ids 0..3 at (-0.30, -0.21), (0.30, -0.21), (0.30, 0.21),
/// (-0.30, 0.21) (anticlockwise from the front-left corner), side 0.04 m.
std::vector<double> default_marker_design();

/// Corner k (0..3) of a marker in the bench plane for print rotation `rot` (0..3): rotation 0
/// puts ArUco corner 0 at the (-x, +y) corner, corner 1 at (+x, +y), 2 at (+x, -y), 3 at
/// (-x, -y) (upright in a nadir image whose y runs along -bench y); rot turns it by -rot x 90 deg.
cv::Point2d marker_corner(const MarkerDesign& m, int k, int rot);

struct LocalizerOptions {
  std::vector<MarkerDesign> markers = parse_marker_design(default_marker_design());
  int expected_pins = 0;                 ///< -1..64; 0: no pins (no search); -1: any number >= 1 (the first search's count is kept until reset)
  double pin_radius_min = 0.004;         ///< m, > 0
  double pin_radius_max = 0.04;          ///< m, > pin_radius_min
  double pin_height = 0.03;              ///< m, top face above the table (fixture design); 0: no correction
  double max_pin_residual_px = 1.0;      ///< RMS edge-point residual of a pin's circle
  double max_marker_rms_px = 1.5;        ///< RMS corner residual of the plate's homography
  double calibration_max_age_s = 5.0;    ///< keep a homography this long without a marker; 0: never
  int marker_period = 10;                ///< once calibrated, search the markers every n-th frame (>= 1)
  double contact_tolerance = 0.002;      ///< m, band beyond R + a counted as touching
  double min_contact_length = 0.004;     ///< m, shortest touching stretch
  double max_end_distance = 0.08;        ///< m, a cable end to its gripper's pose
  ContourOptions contour;                ///< the camera_contours pipeline
  /// Returns false and sets *why naming the member and value if out of range.
  bool IsValid(std::string* why) const;
};

enum class ViewQuality { kOk, kNoCalibration, kPinOccluded, kCableNotFound, kRejected };
const char* to_string(ViewQuality q);

struct PinEstimate {
  int id = 0;                     ///< 0-based, by increasing bench x (ties y)
  cv::Point2d center_m;           ///< bench plane (top face centre mapped at pin_height)
  double radius_m = 0.0;
  cv::Point2d center_px;
  double radius_px = 0.0;         ///< top face: edge_radius_px + the rim ring's width where seen
  double edge_radius_px = 0.0;    ///< the fitted circle: the disc's innermost edge (a rim's inner edge)
  double rms_px = 0.0;            ///< edge-point residual of the circle fit
  /// The top face as the table plane sees it (its image mapped at z = 0): centre offset from
  /// center_m (m; the overhang, away from the camera's nadir) and radius (m). Zero offset and
  /// radius_m when heights are not corrected. contacts_along uses it for the hidden cable.
  cv::Point2d top_offset_m;
  double top_radius_table_m = 0.0;
  double edge_fraction = 0.0;     ///< rays with an accepted edge point
};

struct PinContactEstimate {
  int pin = 0;
  bool touching = false;
  int side = 0;                   ///< +1 anticlockwise walking F -> M, -1 clockwise, 0 not touching
  double wrap_angle = 0.0;        ///< rad, psi >= 0
  double arc_start = 0.0;         ///< m from F
  double min_gap = 0.0;           ///< m, min over the centreline of |p - c| - R - a (< 0: overlap)
};

struct GripperPoses {
  cv::Point2d f;                  ///< m, gripper F (the bench's left) pose
  cv::Point2d m;                  ///< m, gripper M (right)
};

struct LocalizerView {
  ViewQuality quality = ViewQuality::kRejected;
  std::string reason;             ///< empty when kOk
  std::vector<PinEstimate> pins;  ///< in pin order (what was found)
  std::vector<cv::Point2d> cable_m;   ///< bench plane, F end first; empty unless the cable was found
  std::vector<cv::Point2d> cable_px;  ///< the same in pixels
  std::vector<PinContactEstimate> contacts;  ///< one per pin when pins and cable are known
  // Diagnostics.
  int markers_seen = 0;           ///< in this frame's search (0 when not searched)
  bool markers_searched = true;   ///< false: not a marker frame (marker_period), the kept homography
  double marker_rms_px = 0.0;     ///< of the last fit
  double calibration_age_s = 0.0; ///< since the homography was last confirmed by markers
  bool height_corrected = false;  ///< the camera pose was estimated (heights corrected)
  double cable_diameter_m = 0.0;  ///< from the apparent width
  bool pins_tracked = false;      ///< pins refined from the previous frame (no Hough search)
  double ms_calibration = 0.0, ms_pins = 0.0, ms_cable = 0.0;  ///< wall time of steps 1, 2, 3-4
  ContourResult contour;          ///< the pipeline's own result (px)
  bool ok() const { return quality == ViewQuality::kOk; }
};

/// Circle through 2D points: algebraic (Kasa) start, then geometric Gauss-Newton.
struct CircleFit {
  cv::Point2d center;
  double radius = 0.0;
  double rms = 0.0;               ///< geometric residual
  bool ok = false;                ///< >= 3 points, finite, converged
};
CircleFit fit_circle(const std::vector<cv::Point2d>& pts);

/// Step 4 on a centreline (bench m, F end first, >= 2 points) and pins; cable_radius a (m);
/// arc_offset (m) added to every arc_start (F's pose to the first point). One result per pin.
std::vector<PinContactEstimate> contacts_along(const std::vector<cv::Point2d>& cable_m,
                                               const std::vector<PinEstimate>& pins, double cable_radius,
                                               double tolerance, double min_length, double arc_offset);

class FixtureLocalizer {
 public:
  /// Throws std::invalid_argument with LocalizerOptions::IsValid's message.
  explicit FixtureLocalizer(const LocalizerOptions& options);
  ~FixtureLocalizer();

  /// One frame at time t_s (s, the frame's stamp; only differences matter), with the gripper
  /// readback if any. Never throws on a frame (an internal OpenCV error becomes kRejected).
  LocalizerView process(const cv::Mat& image, double t_s, const std::optional<GripperPoses>& grippers);

  bool calibrated() const;
  /// Pixel -> bench plane point at height h (m) above the table; needs calibrated().
  cv::Point2d image_to_bench(const cv::Point2d& px, double h = 0.0) const;
  /// Bench point at height h -> pixel; needs calibrated().
  cv::Point2d bench_to_image(const cv::Point2d& m, double h = 0.0) const;
  /// Estimated focal length (px), 0 if the estimate failed or not calibrated.
  double focal_px() const;
  /// Drops the calibration, the pins and the cable tracking.
  void reset();
  const LocalizerOptions& options() const { return options_; }

 private:
  struct Impl;
  LocalizerOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pliant::sensing
