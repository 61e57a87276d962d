#pragma once
// Dough shape from an overhead camera frame (seed 000 ch. III-IV: the boundary a camera would
// give the shape controller, issue 17). Pure OpenCV + Eigen, no DDS. docs/dough.md.
//
// Per frame:
//   1. grey level (bgr8 -> mono), Otsu threshold: the dough is the bright class, the table the
//      dark one (the dough bench's light dough on a dark table);
//   2. the largest external contour of the bright class (cv::findContours, every boundary
//      pixel); refused when the classes' means differ by less than min_contrast (no dough),
//      when there is none, it is smaller than min_area_px, or it touches the image border;
//   3. sub-pixel edge: at each contour pixel, the grey profile along the outward normal
//      (bilinear, +-profile_half_px) crosses the level midway between the local inside and
//      outside levels (the profile's ends); that crossing is the edge point;
//   4. pixels -> metres through the camera's *specification* (intrinsics + pose over the table
//      plane z = 0, CameraSpec): the plane homography inverted. No marker, no truth;
//   5. area: shoelace of the edge polygon (m^2); contour: the polygon resampled to
//      `samples` points equally spaced in arc length, anticlockwise (m);
//   6. dissimilarity (eq. 4.41): RMS over the resampled contour points of their foot-point
//      distance to the target curve (contact_planner::foot_point). The seed takes the
//      non-actuated boundary points; the camera sees no contacts, so every contour sample
//      counts (docs/dough.md: how this compares with the scorer's true figure).
//
// Thread-safety: a ShapeObserver is a plain value; observe() is const and re-entrant.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

#include "planning/contact_planner/target_curve.hpp"

namespace pliant::shape_observer {

/// The overhead camera as its data sheet and mounting drawing give it: pinhole without
/// distortion, square pixels; pose: camera centre (m) in the object frame, looking down, image
/// x = object x, image y = -object y, then tilted by R = Rz(yaw) Ry(pitch) Rx(roll) (world axes).
struct CameraSpec {
  int width = 1024;                              ///< px
  int height = 768;                              ///< px
  double focal_px = 1400.0;                      ///< px
  double cx = -1.0, cy = -1.0;                   ///< px; < 0: the image centre
  std::array<double, 3> position{0.0, 0.0, 0.5}; ///< m
  std::array<double, 3> rpy_deg{0.0, 0.0, 0.0};  ///< deg
  bool IsValid(std::string* why = nullptr) const;
  /// Homography object plane (x, y, z = 0) -> pixel (homogeneous).
  Eigen::Matrix3d plane_homography() const;
};

struct ObserverOptions {
  int samples = 360;              ///< resampled contour points
  double min_area_px = 500.0;     ///< smaller bright regions are not the dough
  double min_contrast = 40.0;     ///< DN between the Otsu classes' means, else no dough in view
  double profile_half_px = 3.0;   ///< sub-pixel search along the normal, +- px
  int normal_span = 3;            ///< contour pixels either side for the normal
  /// Global samples of the target curve per foot point before Brent's refinement. 32 finds
  /// the same foot points as 256 or 1024 on the ellipse and the diamond (to 1e-12 m, unit
  /// test) for contours within centimetres of the target; 256 cost 7-9 ms per frame, 32 about 2.
  int foot_point_samples = 32;
  bool IsValid(std::string* why = nullptr) const;
};

struct Observation {
  bool ok = false;
  std::string reason;                       ///< why not ok
  std::vector<Eigen::Vector2d> contour;     ///< m, `samples` points, anticlockwise
  double area = 0.0;                        ///< m^2
  double dissimilarity = 0.0;               ///< m (NaN without a target)
  double threshold = 0.0;                   ///< DN (Otsu)
  int edge_points = 0;                      ///< contour pixels
  int unrefined = 0;                        ///< of them, without a sub-pixel crossing
};

class ShapeObserver {
 public:
  /// Throws std::invalid_argument naming the bad option.
  ShapeObserver(const CameraSpec& camera, const ObserverOptions& options);
  /// A mono8 or bgr8 frame of the specified size; target: the curve of eq. 4.41 (nullptr: no
  /// dissimilarity, NaN). A frame of another size or type: ok = false, the reason says so.
  Observation observe(const cv::Mat& frame, const contact_planner::TargetCurve* target) const;
  /// Pixel -> object plane (m).
  Eigen::Vector2d to_plane(const Eigen::Vector2d& px) const;

 private:
  CameraSpec cam_;
  ObserverOptions opt_;
  Eigen::Matrix3d h_inv_;
};

/// Otsu's split of a mono8 image's grey levels (one histogram pass): the threshold (dark
/// class <= threshold < bright class; the level cv::threshold's THRESH_OTSU picks) and the two
/// classes' mean grey levels (0 for an empty class). Throws std::invalid_argument for another
/// image type.
struct GreyClasses {
  int threshold = 0;         ///< DN
  double dark_mean = 0.0;    ///< DN
  double bright_mean = 0.0;  ///< DN
};
GreyClasses otsu_classes(const cv::Mat& mono8);

/// Eq. 4.41 over `points`: RMS of their foot-point distances to `curve` (m); NaN if empty.
double dissimilarity(const contact_planner::TargetCurve& curve, const std::vector<Eigen::Vector2d>& points,
                     int foot_point_samples = 256);

/// The closed polygon `poly` resampled to n points equally spaced in arc length, starting at
/// poly[0] (n >= 3, poly >= 3 points, else std::invalid_argument).
std::vector<Eigen::Vector2d> resample_closed(const std::vector<Eigen::Vector2d>& poly, int n);

/// Signed shoelace area (> 0 anticlockwise).
double polygon_area(const std::vector<Eigen::Vector2d>& poly);

}  // namespace pliant::shape_observer
