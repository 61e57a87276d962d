// fixture_localizer: camera frames (+ the gripper readback, to tell the cable's F end) ->
// routing/view (RoutingView: pins, cable, contacts in bench metres, with a quality). The
// algorithm is fixture_localizer.hpp; this file binds it to ports and parameters. README.md.
#include "sensing/fixture_localizer/fixture_localizer_component.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <sstream>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/logger.hpp"
#include "sensing/fixture_localizer/fixture_localizer.hpp"

namespace pliant::sensing {

namespace {
RoutingViewQuality to_idl(ViewQuality q) {
  switch (q) {
    case ViewQuality::kOk: return RoutingViewQuality::ROUTING_VIEW_OK;
    case ViewQuality::kNoCalibration: return RoutingViewQuality::ROUTING_VIEW_NO_CALIBRATION;
    case ViewQuality::kPinOccluded: return RoutingViewQuality::ROUTING_VIEW_PIN_OCCLUDED;
    case ViewQuality::kCableNotFound: return RoutingViewQuality::ROUTING_VIEW_CABLE_NOT_FOUND;
    case ViewQuality::kRejected: return RoutingViewQuality::ROUTING_VIEW_REJECTED;
  }
  return RoutingViewQuality::ROUTING_VIEW_REJECTED;
}
}  // namespace

class FixtureLocalizerComponent : public runtime::Component {
 public:
  FixtureLocalizerComponent() {
    const LocalizerOptions d;
    image_ = &declare_input<Image>("image", "camera/image", "camera frames (mono8 / bgr8) of the routing bench", "large");
    grippers_ = &declare_input<actuation::DualGripperState>(
        "gripper_state", "dlo/gripper_state", "gripper readback: tells the cable's F end (left gripper) from M");
    view_ = &declare_output<RoutingView>("view", "routing/view", "pins, cable and contacts (bench m) per frame");

    markers_ = declare_parameter("markers", "auto",
                                 "calibration plate design: 'id x y side ...' per ArUco marker (DICT_4X4_50; m, "
                                 "centre in the bench plane); 'auto': the routing plate (ids 0..3 at (+-0.30, "
                                 "+-0.21), side 0.04), as the cable bench's 'auto'");
    expected_pins_ = declare_parameter("expected_pins", 0, "pins on the bench (fewer found: PIN_OCCLUDED); -1: any number >= 1, the first search's count then expected").range(-1, 64);
    pin_radius_range_ = declare_parameter("pin_radius_range", std::vector<double>{d.pin_radius_min, d.pin_radius_max},
                                          "min max radius of a pin (fixture design)")
                            .range(1e-4, 1.0)
                            .unit("m");
    pin_height_ = declare_parameter("pin_height", d.pin_height,
                                    "pin top face above the table (fixture design; 0: no height correction)")
                      .range(0.0, 0.5)
                      .unit("m");
    max_pin_residual_ = declare_parameter("max_pin_residual", d.max_pin_residual_px, "RMS edge residual of a pin's circle")
                            .range(0.01, 100.0)
                            .unit("px");
    max_marker_rms_ = declare_parameter("max_marker_rms", d.max_marker_rms_px, "RMS corner residual of the plate fit")
                          .range(0.01, 100.0)
                          .unit("px");
    calibration_max_age_ = declare_parameter("calibration_max_age", d.calibration_max_age_s,
                                             "keep the homography this long while no marker is seen (0: never)")
                               .range(0.0, 1e6)
                               .unit("s");
    marker_period_ = declare_parameter("marker_period", d.marker_period,
                                       "once calibrated, search the markers every n-th frame (between: the kept "
                                       "homography)")
                         .range(1, 1000000);
    contact_tolerance_ = declare_parameter("contact_tolerance", d.contact_tolerance,
                                           "centreline within pin radius + cable radius + this: touching")
                             .range(0.0, 0.05)
                             .unit("m");
    min_contact_length_ = declare_parameter("min_contact_length", d.min_contact_length,
                                            "shortest touching stretch of the centreline")
                              .range(0.0, 1.0)
                              .unit("m");
    max_end_distance_ = declare_parameter("max_end_distance", d.max_end_distance,
                                          "a cable end farther from its gripper: REJECTED")
                            .range(1e-3, 10.0)
                            .unit("m");
    gripper_timeout_ = declare_parameter("gripper_timeout", 0.5, "an older gripper readback is not used")
                           .range(1e-3, 1e6)
                           .unit("s");
    threshold_ = declare_parameter("gray_threshold", d.contour.gray_threshold, "cable = gray < this (0: Otsu)")
                     .range(0, 255)
                     .unit("DN");
    min_area_ = declare_parameter("min_area", d.contour.min_area_px, "smallest cable region").range(1, 100000000).unit("px");
    points_ = declare_parameter("points", 200, "points of the cable centreline").range(2, 10000);
    max_jump_ = declare_parameter("max_jump", d.contour.max_jump_px, "mean point motion between frames (0: off)")
                    .range(0.0, 1e6)
                    .unit("px");
    threads_ = declare_parameter("opencv_threads", 1, "OpenCV worker threads (0: OpenCV's default)").range(0, 64);

    add_on_sample("image", *image_, [this](const Image& img) { on_image(img); });
  }

 private:
  void on_configure() override {
    LocalizerOptions o;
    try {
      std::vector<double> flat;
      if (*markers_ == "auto") {
        flat = default_marker_design();
      } else {
        std::string text = *markers_;
        std::replace(text.begin(), text.end(), ',', ' ');
        std::istringstream in(text);
        std::string tok;
        while (in >> tok) {
          std::size_t used = 0;
          double x = 0;
          try {
            x = std::stod(tok, &used);
          } catch (const std::exception&) {
            used = 0;
          }
          if (used != tok.size())
            throw std::invalid_argument(fmt::format("markers: '{}' is not a number (nor is the value 'auto')", tok));
          flat.push_back(x);
        }
      }
      o.markers = parse_marker_design(flat);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(e.what());
    }
    PLIANT_THROW_UNLESS(pin_radius_range_->size() == 2, runtime::ConfigureError,
                        "pin_radius_range needs 2 values (min max), got {}", pin_radius_range_->size());
    o.expected_pins = static_cast<int>(*expected_pins_);
    o.pin_radius_min = (*pin_radius_range_)[0];
    o.pin_radius_max = (*pin_radius_range_)[1];
    o.pin_height = *pin_height_;
    o.max_pin_residual_px = *max_pin_residual_;
    o.max_marker_rms_px = *max_marker_rms_;
    o.calibration_max_age_s = *calibration_max_age_;
    o.marker_period = static_cast<int>(*marker_period_);
    o.contact_tolerance = *contact_tolerance_;
    o.min_contact_length = *min_contact_length_;
    o.max_end_distance = *max_end_distance_;
    o.contour.gray_threshold = static_cast<int>(*threshold_);
    o.contour.min_area_px = static_cast<int>(*min_area_);
    o.contour.K = static_cast<int>(*points_);
    o.contour.max_jump_px = *max_jump_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    localizer_ = std::make_unique<FixtureLocalizer>(o);
    if (*threads_ > 0) cv::setNumThreads(static_cast<int>(*threads_));
    log().info("plate of {} markers, {} pins expected, pin height {:.3f} m", o.markers.size(), o.expected_pins,
               o.pin_height);
  }

  void on_finalize() override {
    log().info("finalized: {} frames: {} ok, {} no calibration, {} pin occluded, {} cable not found, {} rejected",
               frames_, counts_[0], counts_[1], counts_[2], counts_[3], counts_[4]);
    if (!times_ms_.empty()) {
      std::vector<double> v = times_ms_;
      std::sort(v.begin(), v.end());
      auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))]; };
      log().info("wall time per frame over the last {} frames: p50 {:.2f} ms, p90 {:.2f} ms, max {:.2f} ms", v.size(),
                 at(0.5), at(0.9), v.back());
    }
  }

  void on_image(const Image& img) {
    const std::string enc = img.encoding().to_string();
    const int type = enc == "mono8" ? CV_8UC1 : enc == "bgr8" ? CV_8UC3 : -1;
    LocalizerView v;
    if (type < 0) {
      v.reason = fmt::format("frame: unsupported encoding '{}' (mono8 or bgr8)", enc);
    } else if (img.width() == 0 || img.height() == 0 || img.step() < img.width() * (type == CV_8UC3 ? 3u : 1u) ||
               img.data().size() < static_cast<std::size_t>(img.step()) * img.height()) {
      v.reason = fmt::format("frame: malformed image {}x{} step {} with {} bytes", img.width(), img.height(), img.step(),
                             img.data().size());
    } else {
      const cv::Mat frame(static_cast<int>(img.height()), static_cast<int>(img.width()), type,
                          const_cast<std::uint8_t*>(img.data().data()), img.step());
      std::optional<GripperPoses> g;
      if (grippers_->has_sample() && !grippers_->stale(*gripper_timeout_)) {
        const auto& s = grippers_->latest();
        g = GripperPoses{cv::Point2d(s.left_pose().x(), s.left_pose().y()),
                         cv::Point2d(s.right_pose().x(), s.right_pose().y())};
      }
      const auto t0 = std::chrono::steady_clock::now();
      v = localizer_->process(frame, static_cast<double>(img.header().stamp_ns()) * 1e-9, g);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (times_ms_.size() < kTimes) times_ms_.push_back(ms);
      else times_ms_[times_next_++ % kTimes] = ms;
    }
    publish(v, img.header().stamp_ns(), img.header().seq());
  }

  void publish(const LocalizerView& v, std::int64_t stamp_ns, std::uint64_t source_seq) {
    ++frames_;
    ++counts_[static_cast<int>(v.quality)];
    RoutingView out;
    out.header(make_header("bench"));
    if (stamp_ns != 0) out.header().stamp_ns(stamp_ns);
    out.quality(to_idl(v.quality));
    out.reason(v.reason);
    out.source_seq(source_seq);
    for (const auto& p : v.pins) {
      PinSighting s;
      s.id(static_cast<std::uint32_t>(p.id));
      s.center().x(p.center_m.x);
      s.center().y(p.center_m.y);
      s.radius(p.radius_m);
      s.center_px().x(p.center_px.x);
      s.center_px().y(p.center_px.y);
      s.radius_px(p.radius_px);
      out.pins().push_back(s);
    }
    for (const auto& p : v.cable_m) {
      common::Vector2 q;
      q.x(p.x);
      q.y(p.y);
      out.cable().push_back(q);
    }
    for (const auto& c : v.contacts) {
      PinContact pc;
      pc.pin(static_cast<std::uint32_t>(c.pin));
      pc.touching(c.touching);
      pc.side(static_cast<std::int8_t>(c.side));
      pc.wrap_angle(c.wrap_angle);
      pc.arc_start(c.arc_start);
      out.contacts().push_back(pc);
    }
    view_->write(out);
    // Every change of quality is logged, repeated failures at the 1st, 10th, 100th... occurrence.
    if (!v.ok()) {
      const std::uint64_t n = ++reason_counts_[v.reason.substr(0, v.reason.find_first_of("0123456789"))];
      if (v.quality != last_ || runtime::worth_logging(n))
        log().warn("frame {}: {} ({} times): {}", source_seq, to_string(v.quality), n, v.reason);
    } else if (last_ != ViewQuality::kOk || frames_ == 1) {
      std::string pins;
      for (const auto& p : v.pins) pins += fmt::format(" {}:({:.4f}, {:.4f}) r {:.4f}", p.id + 1, p.center_m.x, p.center_m.y, p.radius_m);
      log().info("frame {}: ok: {} markers (RMS {:.2f} px, heights {}corrected), pins{}; cable {} points, D {:.4f} m",
                 source_seq, v.markers_seen, v.marker_rms_px, v.height_corrected ? "" : "not ", pins,
                 v.cable_m.size(), v.cable_diameter_m);
    }
    last_ = v.quality;
  }

  runtime::InputPort<Image>* image_;
  runtime::InputPort<actuation::DualGripperState>* grippers_;
  runtime::OutputPort<RoutingView>* view_;
  runtime::Param<std::string> markers_;
  runtime::Param<std::vector<double>> pin_radius_range_;
  runtime::Param<std::int64_t> expected_pins_, marker_period_, threshold_, min_area_, points_, threads_;
  runtime::Param<double> pin_height_, max_pin_residual_, max_marker_rms_, calibration_max_age_, contact_tolerance_,
      min_contact_length_, max_end_distance_, gripper_timeout_, max_jump_;

  std::unique_ptr<FixtureLocalizer> localizer_;
  std::uint64_t frames_ = 0;
  std::uint64_t counts_[5] = {0, 0, 0, 0, 0};
  std::map<std::string, std::uint64_t> reason_counts_;
  ViewQuality last_ = ViewQuality::kOk;
  static constexpr std::size_t kTimes = 1000;
  std::vector<double> times_ms_;
  std::size_t times_next_ = 0;
};

std::unique_ptr<runtime::Component> make_fixture_localizer() { return std::make_unique<FixtureLocalizerComponent>(); }

}  // namespace pliant::sensing
