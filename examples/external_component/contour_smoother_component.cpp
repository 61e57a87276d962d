// contour_smoother: smooths every contour a pliant camera/contour component publishes
// (pliant::sensing::Contour2D, from pliant's installed dlo.idl) with a moving average along its
// points and publishes the result in this project's own type (example::smoothing::SmoothedContour).
#include <algorithm>
#include <cmath>
#include <string>

#include "moving_average.hpp"
#include "pliant/idl/contour_smoothing_traits.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace example::smoothing {

class ContourSmoother : public pliant::runtime::Component {
 public:
  ContourSmoother() {
    in_ = &declare_input<pliant::sensing::Contour2D>("contour", "dlo/contour", "contours to smooth (px)");
    out_ = &declare_output<SmoothedContour>("smoothed", "example/smoothed_contour", "the smoothed contours (px)",
                                            "latched");
    window_ = declare_parameter("window", 5, "points averaged per output point (odd)").range(1, 1001);
    add_on_sample("smooth", *in_, [this](const pliant::sensing::Contour2D& c) { smooth(c); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(*window_ % 2 == 1, pliant::runtime::ConfigureError,
                        "parameter 'window' is {}: it must be odd (a centred window)", *window_);
  }

  void smooth(const pliant::sensing::Contour2D& c) {
    if (c.quality() != pliant::sensing::ContourQuality::CONTOUR_OK) return;  // nothing to smooth
    std::vector<Point> raw(c.points().size());
    std::transform(c.points().begin(), c.points().end(), raw.begin(),
                   [](const pliant::common::Vector2& p) { return Point{p.x(), p.y()}; });
    const auto window = static_cast<std::size_t>(*window_);
    const std::vector<Point> smoothed = moving_average(raw, window);

    SmoothedContour s;
    s.header(c.header());
    s.window(static_cast<std::uint32_t>(window));
    s.source_seq(c.header().seq());
    s.points().resize(smoothed.size());
    double shift = 0.0;
    std::size_t interior = 0;
    for (std::size_t i = 0; i < smoothed.size(); ++i) {
      s.points()[i].x(smoothed[i].x);
      s.points()[i].y(smoothed[i].y);
      if (i >= window / 2 && i + window / 2 < smoothed.size()) {
        shift += std::hypot(smoothed[i].x - raw[i].x, smoothed[i].y - raw[i].y);
        ++interior;
      }
    }
    s.mean_shift_px(interior > 0 ? shift / static_cast<double>(interior) : 0.0);
    out_->write(s);
  }

  pliant::runtime::InputPort<pliant::sensing::Contour2D>* in_;
  pliant::runtime::OutputPort<SmoothedContour>* out_;
  pliant::runtime::Param<std::int64_t> window_;
};

}  // namespace example::smoothing

PLIANT_REGISTER_COMPONENT(example::smoothing::ContourSmoother, "contour_smoother",
                          "Smooths contours with a moving average along their points (out-of-tree example)")
