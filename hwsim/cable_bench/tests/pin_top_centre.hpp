#pragma once
// The sub-pixel centre of a pin's top face in a rendered frame, for the bench's tests (camera and
// component): the component of pixels brighter than the rim/top midpoint that contains the
// expected centre, grown by 2 px into the rim, each pixel weighted by (v - rim) / (top - rim).
#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pliant::hwsim::testing {

inline Eigen::Vector2d measured_top_centre(const cv::Mat& img, const Eigen::Vector2d& guess, double top_level,
                                           double rim_level) {
  cv::Mat bright = img > 0.5 * (top_level + rim_level);
  cv::Mat comp = cv::Mat::zeros(img.rows + 2, img.cols + 2, CV_8U);
  cv::floodFill(bright, comp, cv::Point(static_cast<int>(std::lround(guess.x())), static_cast<int>(std::lround(guess.y()))),
                cv::Scalar(128), nullptr, cv::Scalar(), cv::Scalar(), 4 | cv::FLOODFILL_MASK_ONLY | (255 << 8));
  cv::Mat mask = comp(cv::Rect(1, 1, img.cols, img.rows)).clone();
  cv::dilate(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      if (!mask.at<std::uint8_t>(y, x)) continue;
      const double w = std::clamp((img.at<std::uint8_t>(y, x) - rim_level) / (top_level - rim_level), 0.0, 1.0);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  return {sx / sw, sy / sw};
}

}  // namespace pliant::hwsim::testing
