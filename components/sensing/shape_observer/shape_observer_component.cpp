// shape_observer: the dough's boundary, area and dissimilarity (eq. 4.41) measured from the
// overhead camera's frames (sensing::Image) through the camera's specification (intrinsics and
// pose given as parameters, the data sheet's values; never the bench's). Outputs, per frame:
//   shape          sensing::DoughShape: boundary = the contour (m, `samples` points equally
//                  spaced in arc length, anticlockwise), area (m^2); contacts and forces empty
//                  (the camera sees no contacts). Not published for a refused frame.
//   dissimilarity  common::VectorStamped, data = [dissimilarity (m), area (m^2), ok (1/0)];
//                  a refused frame gives [NaN, NaN, 0] (counted, logged at 1, 10, 100, ...).
// The algorithm is shape_observer.hpp. docs/dough.md.
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "planning/contact_planner/target_curve.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/main.hpp"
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
    add_on_sample("image", *image_, [this](const sensing::Image& img) { on_image(img); });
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

  void on_finalize() override {
    log().info("finalized: {} frames, {} refused; mean {:.2f} ms per frame", frames_, refused_,
               frames_ ? total_ms_ / frames_ : 0.0);
  }

  void refuse(const sensing::Image& img, const std::string& why) {
    ++refused_;
    if (runtime::worth_logging(refused_)) log().warn("frame {} refused: {} ({} so far)", img.header().seq(), why, refused_);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    common::VectorStamped v;
    v.header(img.header());
    v.header().frame_id("object");
    v.data({nan, nan, 0.0});
    dissim_->write(v);
  }

  void on_image(const sensing::Image& img) {
    ++frames_;
    const std::string enc = img.encoding().to_string();
    const int type = enc == "mono8" ? CV_8UC1 : enc == "bgr8" ? CV_8UC3 : -1;
    if (type < 0) return refuse(img, fmt::format("unsupported encoding '{}' (mono8 or bgr8)", enc));
    if (img.width() == 0 || img.height() == 0 || img.step() < img.width() * (type == CV_8UC3 ? 3u : 1u) ||
        img.data().size() < static_cast<std::size_t>(img.step()) * img.height())
      return refuse(img, fmt::format("malformed image {}x{} step {} with {} bytes", img.width(), img.height(), img.step(),
                                     img.data().size()));
    const cv::Mat view(static_cast<int>(img.height()), static_cast<int>(img.width()), type,
                       const_cast<std::uint8_t*>(img.data().data()), img.step());
    const auto t0 = std::chrono::steady_clock::now();
    const Observation o = observer_->observe(view, curve_.get());
    total_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!o.ok) return refuse(img, o.reason);
    sensing::DoughShape s;
    s.header(img.header());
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
  std::uint64_t frames_ = 0, refused_ = 0;
  double total_ms_ = 0.0;
};

}  // namespace pliant::shape_observer

PLIANT_REGISTER_COMPONENT(pliant::shape_observer::ShapeObserverComponent, "shape_observer",
                          "Dough boundary, area and dissimilarity (eq. 4.41) from the overhead camera")
