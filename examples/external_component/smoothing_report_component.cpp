// smoothing_report: ends the example deployment with a task result once it has received
// `expect` smoothed contours (the result line of `pliant launch`), or fails after `timeout`.
#include "pliant/idl/contour_smoothing_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace example::smoothing {

class SmoothingReport : public pliant::runtime::Component {
 public:
  SmoothingReport() {
    in_ = &declare_input<SmoothedContour>("smoothed", "example/smoothed_contour", "smoothed contours");
    expect_ = declare_parameter("expect", 1, "smoothed contours after which the task succeeds").min(1);
    timeout_ = declare_parameter("timeout", 20.0, "s after activation before the task fails").min(0.0).unit("s");
    add_on_sample("count", *in_, [this](const SmoothedContour& s) { on_sample(s); });
    add_periodic("watchdog", 10.0, [this] { check_timeout(); });
  }

 private:
  void on_activate() override { activated_at_ = now_s(); }
  void on_sample(const SmoothedContour& s) {
    if (done_) return;
    ++received_;
    if (received_ < *expect_) return;
    done_ = true;
    publish_result(true,
                   {{"received", static_cast<double>(received_), "1"},
                    {"points", static_cast<double>(s.points().size()), "1"},
                    {"window", static_cast<double>(s.window()), "1"},
                    {"mean_shift_px", s.mean_shift_px(), "px"}},
                   "received the smoothed contours");
  }
  void check_timeout() {
    if (done_ || now_s() - activated_at_ < *timeout_) return;
    done_ = true;
    publish_result(false, {{"received", static_cast<double>(received_), "1"}}, "timed out waiting for smoothed contours");
  }

  pliant::runtime::InputPort<SmoothedContour>* in_;
  pliant::runtime::Param<std::int64_t> expect_;
  pliant::runtime::Param<double> timeout_;
  double activated_at_ = 0.0;
  std::int64_t received_ = 0;
  bool done_ = false;
};

}  // namespace example::smoothing

PLIANT_REGISTER_COMPONENT(example::smoothing::SmoothingReport, "smoothing_report",
                          "Reports a task result after the expected smoothed contours (out-of-tree example)")
