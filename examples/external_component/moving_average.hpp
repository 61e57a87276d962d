#pragma once
// A centred moving average along an ordered polyline (the algorithm, without DDS).
//
// Output point i is the mean of the `window` input points centred on i. Near the ends the
// window shrinks symmetrically (point 0 and the last point are kept), so the output has as
// many points as the input and its ends stay where they were. `window` must be odd and >= 1;
// a polyline shorter than the window is smoothed with the largest window that fits.

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace example::smoothing {

struct Point {
  double x = 0.0, y = 0.0;
};

inline std::vector<Point> moving_average(const std::vector<Point>& in, std::size_t window) {
  if (window == 0 || window % 2 == 0)
    throw std::invalid_argument("moving_average: window must be odd and >= 1, got " + std::to_string(window));
  const std::size_t n = in.size();
  std::vector<Point> out(n);
  const std::size_t half = window / 2;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t h = std::min({half, i, n - 1 - i});
    Point sum;
    for (std::size_t k = i - h; k <= i + h; ++k) {
      sum.x += in[k].x;
      sum.y += in[k].y;
    }
    const double m = static_cast<double>(2 * h + 1);
    out[i] = {sum.x / m, sum.y / m};
  }
  return out;
}

}  // namespace example::smoothing
