#pragma once
// shape_observer: the dough's boundary, area and dissimilarity (eq. 4.41) measured from the
// overhead camera's frames (sensing::Image) through the camera's specification (intrinsics and
// pose given as parameters, the data sheet's values; never the bench's). Outputs, per frame:
//   shape          sensing::DoughShape: boundary = the contour (m, `samples` points equally
//                  spaced in arc length, anticlockwise), area (m^2); contacts and forces empty
//                  (the camera sees no contacts). Not published for a refused frame.
//   dissimilarity  common::VectorStamped, data = [dissimilarity (m), area (m^2), ok (1/0)];
//                  a refused frame gives [NaN, NaN, 0] (counted, logged at 1, 10, 100, ...).
// `threaded` = false (default): a frame is processed and its outputs written in the lockstep
// round that delivers it. true: it is processed on a thread of its own (a copy of the frame),
// and its outputs are written at the first tick of the `publish_rate` timer after the frame
// arrived (waiting for the thread if it is not done): the same outputs with the same stamps,
// up to 1/publish_rate later in sim time, at sim instants that do not depend on the wall
// time; the 3-5 ms per frame leave the delivering round (docs/dough.md "Speed"). A frame that
// arrives while the previous one is in flight writes the previous one's outputs first.
// The algorithm is shape_observer.hpp. docs/dough.md.
#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <memory>
#include <optional>

#include "planning/contact_planner/target_curve.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/component.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/logger.hpp"
#include "sensing/shape_observer/shape_observer.hpp"

namespace pliant::shape_observer {

class ShapeObserverComponent : public runtime::Component {
 public:
  ShapeObserverComponent() {
    image_ = &declare_input<sensing::Image>("image", "dough/image", "overhead camera frames (mono8 / bgr8)", "large");
    shape_ = &declare_output<sensing::DoughShape>("shape", "dough/observed_shape",
                                                  "measured boundary (m) and area (m^2); no contacts", "sensor");
    dissim_ = &declare_output<common::VectorStamped>("dissimilarity", "dough/observed_dissimilarity",
                                                     "[dissimilarity eq. 4.41 (m), area (m^2), ok (1/0)]", "sensor");
    width_ = declare_parameter("width", 1024, "camera specification: image width").range(16, 8192).unit("px");
    height_ = declare_parameter("height", 768, "camera specification: image height").range(16, 8192).unit("px");
    focal_ = declare_parameter("focal_px", 1400.0, "camera specification: focal length").range(1.0, 1e5).unit("px");
    position_ = declare_parameter("camera_position", std::vector<double>{0.0, 0.0, 0.5},
                                  "camera specification: centre (x, y, z) over the object frame's table plane")
                    .range(-10.0, 10.0)
                    .unit("m");
    rpy_ = declare_parameter("camera_rpy_deg", std::vector<double>{0.0, 0.0, 0.0},
                             "camera specification: roll, pitch, yaw from looking straight down")
               .range(-45.0, 45.0)
               .unit("deg");
    samples_ = declare_parameter("samples", 360, "contour points published (equal arc length)").range(8, 100000);
    target_ = declare_parameter("target", "ellipse", "target curve of the dissimilarity").choices({"ellipse", "diamond", "file"});
    semi_axes_ = declare_parameter("semi_axes", std::vector<double>{0.05, 0.032}, "ellipse semi-axes").range(1e-3, 1.0).unit("m");
    diamond_ = declare_parameter("diamond_a", 0.05, "diamond vertex distance").range(1e-3, 1.0).unit("m");
    file_ = declare_path_parameter("target_file", "", "target = file: the contour file");
    threaded_ = declare_parameter("threaded", false,
                                  "true: frames processed on a thread of their own, outputs written at the first "
                                  "publish_rate tick after the frame arrived; false: in the round that delivers it");
    publish_rate_ = declare_parameter("publish_rate", 20.0, "threaded: the rate of the instants at which outputs are written")
                        .range(0.1, 1000.0)
                        .unit("Hz");
    add_on_sample("image", *image_, [this](const sensing::Image& img) { on_image(img); });
    add_periodic("publish", publish_rate_, [this] { publish_due(); });
  }

 private:
  void on_configure() override {
    PLIANT_THROW_UNLESS(position_->size() == 3 && rpy_->size() == 3, runtime::ConfigureError,
                        "camera_position and camera_rpy_deg need 3 values each");
    CameraSpec cam;
    cam.width = static_cast<int>(*width_);
    cam.height = static_cast<int>(*height_);
    cam.focal_px = *focal_;
    for (int k = 0; k < 3; ++k) cam.position[k] = (*position_)[k], cam.rpy_deg[k] = (*rpy_)[k];
    ObserverOptions o;
    o.samples = static_cast<int>(*samples_);
    try {
      curve_ = std::make_unique<contact_planner::TargetCurve>(
          contact_planner::TargetCurve::Named(*target_, (*semi_axes_)[0], (*semi_axes_)[1], *diamond_, *file_));
      observer_ = std::make_unique<ShapeObserver>(cam, o);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(e.what());
    }
  }

  // A frame still in flight when the component stops is waited for, not published.
  void drop_pending() {
    if (!pending_) return;
    pending_->result.wait();
    pending_.reset();
    ++unpublished_;
  }
  void on_deactivate() override { drop_pending(); }

  void on_finalize() override {
    drop_pending();
    log().info("finalized: {} frames, {} refused, {} in flight at the end (not published); mean {:.2f} ms per frame", frames_,
               refused_, unpublished_, frames_ ? total_ms_ / frames_ : 0.0);
  }

  void refuse(const common::Header& frame_header, const std::string& why) {
    ++refused_;
    if (runtime::worth_logging(refused_)) log().warn("frame {} refused: {} ({} so far)", frame_header.seq(), why, refused_);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    common::VectorStamped v;
    v.header(frame_header);
    v.header().frame_id("object");
    v.data({nan, nan, 0.0});
    dissim_->write(v);
  }

  void on_image(const sensing::Image& img) {
    publish_pending();  // the previous frame's outputs first (one frame in flight)
    ++frames_;
    const std::string enc = img.encoding().to_string();
    const int type = enc == "mono8" ? CV_8UC1 : enc == "bgr8" ? CV_8UC3 : -1;
    if (type < 0) return refuse(img.header(), fmt::format("unsupported encoding '{}' (mono8 or bgr8)", enc));
    if (img.width() == 0 || img.height() == 0 || img.step() < img.width() * (type == CV_8UC3 ? 3u : 1u) ||
        img.data().size() < static_cast<std::size_t>(img.step()) * img.height())
      return refuse(img.header(), fmt::format("malformed image {}x{} step {} with {} bytes", img.width(), img.height(),
                                              img.step(), img.data().size()));
    const cv::Mat view(static_cast<int>(img.height()), static_cast<int>(img.width()), type,
                       const_cast<std::uint8_t*>(img.data().data()), img.step());
    if (!*threaded_) return publish(img.header(), process(view));
    // The thread's own copy: the sample is the runtime's once this callback returns.
    Pending p;
    p.header = img.header();
    p.arrived_ns = now_ns();
    view.copyTo(p.frame);
    p.result = std::async(std::launch::async, [this, frame = p.frame] { return process(frame); });  // shares the buffer
    pending_.emplace(std::move(p));
  }

  // The observation of one frame (any thread: observe() is const, total_ms_ is this
  // thread's alone while a frame is in flight).
  Observation process(const cv::Mat& frame) {
    const auto t0 = std::chrono::steady_clock::now();
    Observation o = observer_->observe(frame, curve_.get());
    total_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return o;
  }

  // publish_rate tick: the frame in flight, if it arrived before this instant.
  void publish_due() {
    if (pending_ && pending_->arrived_ns < now_ns()) publish_pending();
  }

  void publish_pending() {
    if (!pending_) return;
    Pending p = std::move(*pending_);
    pending_.reset();
    publish(p.header, p.result.get());
  }

  void publish(const common::Header& frame_header, const Observation& o) {
    if (!o.ok) return refuse(frame_header, o.reason);
    sensing::DoughShape s;
    s.header(frame_header);
    s.header().frame_id("object");
    s.boundary().resize(o.contour.size());
    for (std::size_t k = 0; k < o.contour.size(); ++k) {
      s.boundary()[k].x(o.contour[k].x());
      s.boundary()[k].y(o.contour[k].y());
    }
    s.area(o.area);
    shape_->write(s);
    common::VectorStamped v;
    v.header(s.header());
    v.data({o.dissimilarity, o.area, 1.0});
    dissim_->write(v);
  }

  runtime::InputPort<sensing::Image>* image_;
  runtime::OutputPort<sensing::DoughShape>* shape_;
  runtime::OutputPort<common::VectorStamped>* dissim_;
  runtime::Param<std::int64_t> width_, height_, samples_;
  runtime::Param<double> focal_, diamond_;
  runtime::Param<std::vector<double>> position_, rpy_, semi_axes_;
  runtime::Param<std::string> target_, file_;
  std::unique_ptr<contact_planner::TargetCurve> curve_;
  std::unique_ptr<ShapeObserver> observer_;
  runtime::Param<bool> threaded_;
  runtime::Param<double> publish_rate_;
  std::uint64_t frames_ = 0, refused_ = 0, unpublished_ = 0;
  double total_ms_ = 0.0;
  // The frame in flight (threaded): its thread reads `frame` and writes total_ms_ until
  // `result` is ready. Declared last: destroyed (its thread waited for) before what it uses.
  struct Pending {
    common::Header header;
    std::int64_t arrived_ns = 0;
    cv::Mat frame;
    std::future<Observation> result;
  };
  std::optional<Pending> pending_;
};

/// The component as the executable and the container construct it.
std::unique_ptr<runtime::Component> make_shape_observer();

}  // namespace pliant::shape_observer
