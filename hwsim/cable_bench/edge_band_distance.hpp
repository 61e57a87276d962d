// The exact signed distance of pixel centres to a polygon near its edges, for the region
// renderer (CableCamera::render_regions). In a header of its own so that the unit test can hold
// it against OpenCV pixel by pixel.
#pragma once

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <vector>

namespace pliant::hwsim::detail {

// cv::pointPolygonTest(poly, (x, y), true) at the pixel centres of a region's edge band, bit for
// bit: the same float differences widened to double, the same running minimum over the edges in
// their order, the same crossing count. But a pixel visits only the edges within kReach px of it
// (the others cannot be its nearest: a far edge's distance exceeds the minimum by far more than
// any rounding, so it never takes part in a tie) and, for the count, only the edges that cross
// its row (the others fail OpenCV's row test); one with no edge nearer than kReach - 1 px (never
// in the band, which lies within ~6 px of an edge) falls back to OpenCV itself. Per frame of the
// dough camera: ~5000 band pixels x 72 edges in OpenCV (1.2 ms idle), ~4 edges here.
class EdgeBandDistance {
 public:
  /// `poly` (kept by reference: it must outlive this) in the coordinates of an image of `rows`
  /// rows; the distance is asked at pixel centres (x, y), 0 <= y < rows.
  EdgeBandDistance(const std::vector<cv::Point2f>& poly, int rows) : poly_(poly), near_(rows), cross_(rows) {
    const int n = static_cast<int>(poly.size());
    for (int i = 0; i < n; ++i) {
      const cv::Point2f a = poly[(i + n - 1) % n], b = poly[i];  // OpenCV's edge i: vertex i-1 -> i
      const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - kReach)));
      const int y1 = std::min(rows - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + kReach)));
      for (int y = y0; y <= y1; ++y) {
        near_[y].push_back(i);
        const float py = static_cast<float>(y);
        if (!((a.y <= py && b.y <= py) || (a.y > py && b.y > py))) cross_[y].push_back(i);
      }
    }
  }

  /// The signed distance (> 0 inside) of pixel centre (x, y), as cv::pointPolygonTest(poly, (x, y), true).
  double operator()(int x, int y) const {
    const int n = static_cast<int>(poly_.size());
    const cv::Point2f pt(static_cast<float>(x), static_cast<float>(y));
    double min_dist_num = FLT_MAX, min_dist_denom = 1;
    for (const int i : near_[y]) {
      const cv::Point2f v0 = poly_[(i + n - 1) % n], v = poly_[i];
      if (pt.x < std::min(v0.x, v.x) - kReach || pt.x > std::max(v0.x, v.x) + kReach) continue;
      const double dx = v.x - v0.x, dy = v.y - v0.y;
      const double dx1 = pt.x - v0.x, dy1 = pt.y - v0.y;
      const double dx2 = pt.x - v.x, dy2 = pt.y - v.y;
      double dist_num, dist_denom = 1;
      if (dx1 * dx + dy1 * dy <= 0) {
        dist_num = dx1 * dx1 + dy1 * dy1;
      } else if (dx2 * dx + dy2 * dy >= 0) {
        dist_num = dx2 * dx2 + dy2 * dy2;
      } else {
        dist_num = dy1 * dx - dx1 * dy;
        dist_num *= dist_num;
        dist_denom = dx * dx + dy * dy;
      }
      if (dist_num * min_dist_denom < min_dist_num * dist_denom) {
        min_dist_num = dist_num;
        min_dist_denom = dist_denom;
      }
    }
    if (!(min_dist_num < (kReach - 1.0) * (kReach - 1.0) * min_dist_denom))
      return cv::pointPolygonTest(poly_, pt, true);
    int counter = 0;
    for (const int i : cross_[y]) {
      const cv::Point2f v0 = poly_[(i + n - 1) % n], v = poly_[i];
      if (v0.x < pt.x && v.x < pt.x) continue;
      const double dx = v.x - v0.x, dy = v.y - v0.y;
      const double dx1 = pt.x - v0.x, dy1 = pt.y - v0.y;
      double dist_num = dy1 * dx - dx1 * dy;
      if (dy < 0) dist_num = -dist_num;
      counter += dist_num > 0;
    }
    // OpenCV stops counting at a zero distance; the result is then +-0, the same coverage.
    const double result = std::sqrt(min_dist_num / min_dist_denom);
    return counter % 2 == 0 ? -result : result;
  }

 private:
  static constexpr float kReach = 8.0f;  // px
  const std::vector<cv::Point2f>& poly_;
  std::vector<std::vector<int>> near_, cross_;  // per row: edges within kReach rows / crossing it
};

}  // namespace pliant::hwsim::detail
