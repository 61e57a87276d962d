#pragma once
// Cable centreline extraction from camera frames (pure OpenCV, no DDS): seed 001 §4.5.2
// (missing from the seed; reconstructed, see README.md) and Fig. 5.15/5.19.
//
// Pipeline per frame (all in pixels of the full image, (0, 0) = centre of the top-left pixel,
// x right, y down):
//   1. segmentation in the ROI: gray mode `gray < gray_threshold` (0: Otsu), or HSV mode
//      `inRange(hsv_low, hsv_high)` (plus the hue-wrapped range for red when hsv_wrap_red);
//   2. morphology: opening (specks) then closing (holes), elliptic kernels;
//   3. candidates: 8-connected components of at least min_area_px. None -> NOT_FOUND; a mask
//      covering more than max_area_fraction of the ROI -> NOT_FOUND (all-dark frame); a second
//      component of at least second_candidate_ratio x the largest -> AMBIGUOUS (two cables);
//   4. topology: Zhang-Suen thinning of the candidate (cv::ximgproc::thinning; on the mask
//      reduced to an apparent width of ~5 px when the sub-pixel step is on), geodesic
//      diameter of the skeleton (Dijkstra, 8-neighbours) = the cable's path between its two
//      ends; any skeleton pixel farther than branch_tolerance from that path -> REJECTED
//      (branching: crossing, loop, knot or an attached blob);
//   5. geometry: the path's ends are trimmed by one width (thinning spurs into the corners
//      of the flat ends), points every ~2 px are re-centred to sub-pixel accuracy across the
//      cable (mid-point of the two edge crossings of the half-contrast level on a profile
//      along the normal), and each end is extended along a quadratic fit of the last
//      ~3 widths until the profile along it drops below the half-contrast level;
//   6. ordering: the first end is the one nearest the previous accepted contour's first point
//      (tracking), else nearest the reference point if one is set, else by `first_end`;
//   7. resampling to K points equally spaced in arc length;
//   8. checks: length >= min_length_px; with tracking, the mean point-to-point distance to
//      the previous contour <= max_jump_px and the relative length change <=
//      max_length_change, else REJECTED. After reset_after_rejections consecutive tracking
//      rejections the tracking is dropped (the next good frame is accepted as a new start).
// Rejected / not-found frames leave the tracking state unchanged.

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pliant::sensing {

struct ContourOptions {
  std::string mode = "gray";                   ///< "gray" (dark cable) | "hsv" (coloured cable)
  int gray_threshold = 100;                    ///< DN: cable = gray < this; 0 = Otsu
  std::array<int, 3> hsv_low{0, 100, 100};     ///< OpenCV HSV (H 0..179)
  std::array<int, 3> hsv_high{10, 255, 255};
  bool hsv_wrap_red = true;                    ///< also accept H in [180 - hsv_high[0], 179]
  cv::Rect roi;                                ///< empty = whole image
  int open_kernel_px = 3;                      ///< 0 = no opening
  int close_kernel_px = 5;                     ///< 0 = no closing
  int min_area_px = 400;                       ///< smallest candidate region
  double max_area_fraction = 0.3;              ///< of the ROI: beyond = not a cable
  double second_candidate_ratio = 0.25;        ///< second region >= ratio x largest: ambiguous
  double branch_tolerance_px = 0.0;            ///< 0 = max(1.2 x width, 6 px)
  bool subpixel = true;                        ///< step 5 refinement (false: pixel skeleton)
  int K = 100;                                 ///< output points, >= 2
  double min_length_px = 50.0;
  std::string first_end = "left";              ///< "left" | "right" | "top" | "bottom" (first frame)
  double max_jump_px = 80.0;                   ///< 0 = off
  double max_length_change = 0.25;             ///< 0 = off
  int reset_after_rejections = 5;              ///< >= 1
  /// Returns false and sets *why naming the member and value if out of range.
  bool IsValid(std::string* why) const;
};

enum class ContourStatus { kOk, kNotFound, kAmbiguous, kRejected };
const char* to_string(ContourStatus s);

struct ContourResult {
  ContourStatus status = ContourStatus::kNotFound;
  std::string reason;                   ///< empty when kOk
  std::vector<cv::Point2d> points;      ///< px, K points, first end first; empty unless kOk
  double length_px = 0.0;               ///< polyline length of the centreline
  double width_px = 0.0;                ///< mean apparent cable width (area / length)
  bool ok() const { return status == ContourStatus::kOk; }
};

class ContourExtractor {
 public:
  /// Throws std::invalid_argument with ContourOptions::IsValid's message.
  explicit ContourExtractor(const ContourOptions& options);

  /// One frame: CV_8UC1 (gray) or CV_8UC3 (BGR). Other types, an empty image or a ROI outside
  /// the image give kRejected with the reason (no throw). HSV mode needs BGR.
  ContourResult extract(const cv::Mat& image);

  /// Drops the tracking state (the next frame is oriented by reference / first_end).
  void reset_tracking();
  /// Orientation for the first frame: the end nearest this point comes first.
  void set_reference_first_point(const cv::Point2d& p) { reference_ = p; }
  void clear_reference() { reference_.reset(); }
  bool tracking() const { return !previous_.empty(); }
  const ContourOptions& options() const { return options_; }

 private:
  ContourResult fail(ContourStatus s, std::string reason);
  ContourOptions options_;
  std::vector<cv::Point2d> previous_;
  double previous_length_ = 0.0;
  int consecutive_rejections_ = 0;
  std::optional<cv::Point2d> reference_;
  // Scratch buffers reused across frames.
  cv::Mat gray_, mask_, tmp_, tmp_small_, labels_, stats_, centroids_, comp_, skel_, dark_;
};

/// Polyline utilities (px).
double polyline_length(const std::vector<cv::Point2d>& p);
/// K >= 2 points equally spaced in arc length along p (>= 2 points).
std::vector<cv::Point2d> resample_by_arc_length(const std::vector<cv::Point2d>& p, int K);
/// Distance from q to the polyline p (min over segments).
double distance_to_polyline(const cv::Point2d& q, const std::vector<cv::Point2d>& p);

}  // namespace pliant::sensing
